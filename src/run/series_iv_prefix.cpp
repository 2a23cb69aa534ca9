#include "run/series_iv_prefix.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <stdexcept>

#include "spec/sha256.hpp"
#include "store/atomic_file.hpp"
#include "store/payload_writer.hpp"
#include "version/code_version.hpp"

namespace demlab::run {

namespace {
// The spec less what does not shape the uniform stage: the condition, the increment, the label
// and the thread count (which changes no bit).
nlohmann::json uniform_stage_spec(const nlohmann::json& canonical) {
    nlohmann::json c = canonical;
    c["loading"].erase("condition");
    c["loading"].erase("increment");
    c.erase("label");
    c["numerics"].erase("threads");
    return c;
}
}  // namespace

std::string series_iv_prefix_key(const nlohmann::json& canonical) {
    return spec::sha256_hex(std::string("series-iv-prefix-1:") + code_version() + ":" +
                            uniform_stage_spec(canonical).dump());
}

SeriesIvPrefix series_iv_prefix(const std::filesystem::path& cache, const std::string& key) {
    return {cache / ("prefix-" + key + ".ckpt"), cache / ("prefix-" + key + ".h5")};
}

std::optional<store::CheckpointFile> reuse_series_iv_prefix(
    const SeriesIvPrefix& prefix, const std::filesystem::path& payload, std::uint32_t state_version,
    const std::function<bool(const store::CheckpointFile&)>& usable) {
    if (!std::filesystem::exists(prefix.checkpoint) ||
        !std::filesystem::exists(store::partial_path_for(prefix.payload)))
        return std::nullopt;
    try {
        auto stored = store::load_checkpoint(prefix.checkpoint);
        if (stored && stored->version != state_version)
            throw std::runtime_error("stored prefix has an older state layout");
        if (!stored) return std::nullopt;  // removed since the test above
        if (usable && !usable(*stored)) return std::nullopt;
        // The payload's own leftovers (a journal of its last partial) must not touch the copy.
        for (const auto& f : store::partial_files_for(payload)) std::filesystem::remove(f);
        store::copy_file_atomically(store::partial_path_for(prefix.payload),
                                    store::partial_path_for(payload));
        return stored;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

namespace {
constexpr std::string_view kUniformStem = "uniform-";
constexpr std::string_view kCheckpointSuffix = ".ckpt";
}  // namespace

std::string series_iv_uniform_key(const nlohmann::json& canonical) {
    nlohmann::json c = uniform_stage_spec(canonical);
    c["loading"].erase("gamma_o");
    return spec::sha256_hex(std::string("series-iv-uniform-1:") + code_version() + ":" + c.dump());
}

SeriesIvPrefix series_iv_uniform_point(const std::filesystem::path& cache, const std::string& key,
                                       std::int64_t step) {
    char digits[32];
    std::snprintf(digits, sizeof digits, "%012lld", static_cast<long long>(step));
    const std::string stem = std::string(kUniformStem) + key + "-" + digits;
    return {cache / (stem + std::string(kCheckpointSuffix)), cache / (stem + ".h5")};
}

std::vector<std::pair<std::int64_t, SeriesIvPrefix>> series_iv_uniform_points(
    const std::filesystem::path& cache, const std::string& key) {
    std::vector<std::pair<std::int64_t, SeriesIvPrefix>> out;
    const std::string head = std::string(kUniformStem) + key + "-";
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(cache, ec)) {
        const std::string name = e.path().filename().string();
        if (!name.starts_with(head) || !name.ends_with(kCheckpointSuffix)) continue;
        const std::string digits =
            name.substr(head.size(), name.size() - head.size() - kCheckpointSuffix.size());
        if (digits.size() != 12 || !std::all_of(digits.begin(), digits.end(), [](unsigned char ch) {
                return std::isdigit(ch) != 0;
            }))
            continue;  // an atomic write's temporary, or not ours
        const std::int64_t step = std::stoll(digits);
        out.emplace_back(step, series_iv_uniform_point(cache, key, step));
    }
    std::sort(out.begin(), out.end(),
              [](const auto& a, const auto& b) { return a.first > b.first; });
    return out;
}

void store_series_iv_prefix(const SeriesIvPrefix& prefix, const std::filesystem::path& partial,
                            const store::CheckpointFile& checkpoint) {
    // The checkpoint names the prefix as stored, so it goes last: before it is renamed into place
    // a reader finds no prefix (or the one stored before, whose partial is the same state: the
    // key fixes spec and build), after it the partial it pairs with is already whole.
    store::copy_file_atomically(partial, store::partial_path_for(prefix.payload));
    store::save_checkpoint(prefix.checkpoint, checkpoint);
}

}  // namespace demlab::run
