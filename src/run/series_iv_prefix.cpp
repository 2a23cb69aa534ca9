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

constexpr std::string_view kPrefixStem = "prefix-";
constexpr std::string_view kUniformStem = "uniform-";
constexpr std::string_view kCheckpointSuffix = ".ckpt";

// A stored stage's files from its stem: <stem>.ckpt and the partial of <stem>.h5.
SeriesIvPrefix stage_files(const std::filesystem::path& cache, const std::string& stem) {
    return {cache / (stem + std::string(kCheckpointSuffix)), cache / (stem + ".h5")};
}
}  // namespace

std::string series_iv_prefix_key(const nlohmann::json& canonical) {
    return spec::sha256_hex(std::string("series-iv-prefix-1:") + code_version() + ":" +
                            uniform_stage_spec(canonical).dump());
}

SeriesIvPrefix series_iv_prefix(const std::filesystem::path& cache, const std::string& key) {
    return stage_files(cache, std::string(kPrefixStem) + key);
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
        // Its last use, which trim_series_iv_stages keeps the latest of.
        std::error_code ec;
        std::filesystem::last_write_time(prefix.checkpoint,
                                         std::filesystem::file_time_type::clock::now(), ec);
        return stored;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

namespace {
constexpr std::string_view kPartialSuffix = ".h5.partial";

bool all_digits(std::string_view s) {
    return std::all_of(s.begin(), s.end(), [](unsigned char ch) { return std::isdigit(ch) != 0; });
}
bool all_hex(std::string_view s) {
    return std::all_of(s.begin(), s.end(), [](unsigned char ch) { return std::isxdigit(ch) != 0; });
}

// The stem (name less its suffix) of a stored stage: prefix-<key> or uniform-<key>-<12 digits>,
// the key 64 hex digits. Anything else in the cache (packings, temporaries) is not one.
bool is_stage_stem(std::string_view stem) {
    constexpr std::size_t kKey = 64;
    if (stem.starts_with(kPrefixStem)) {
        const auto key = stem.substr(kPrefixStem.size());
        return key.size() == kKey && all_hex(key);
    }
    if (!stem.starts_with(kUniformStem)) return false;
    const auto rest = stem.substr(kUniformStem.size());
    return rest.size() == kKey + 13 && rest[kKey] == '-' && all_hex(rest.substr(0, kKey)) &&
           all_digits(rest.substr(kKey + 1));
}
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
    return stage_files(cache, std::string(kUniformStem) + key + "-" + digits);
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
        if (digits.size() != 12 || !all_digits(digits))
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

std::vector<std::filesystem::path> trim_series_iv_stages(
    const std::filesystem::path& cache, std::uintmax_t max_bytes,
    std::filesystem::file_time_type orphaned_before) {
    namespace fs = std::filesystem;
    struct Stage {
        fs::file_time_type used;
        std::uintmax_t bytes = 0;
        SeriesIvPrefix files;
    };
    std::vector<Stage> stages;
    std::vector<std::string> partials;  // stems: those without a checkpoint were cut short
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(cache, ec)) {
        const std::string name = e.path().filename().string();
        std::error_code fec;
        if (name.ends_with(kCheckpointSuffix)) {
            const std::string stem = name.substr(0, name.size() - kCheckpointSuffix.size());
            if (!is_stage_stem(stem)) continue;
            Stage s{{}, 0, stage_files(cache, stem)};
            s.used = e.last_write_time(fec);
            if (fec) continue;  // removed meanwhile
            s.bytes = e.file_size(fec);
            if (fec) continue;
            for (const auto& f : store::partial_files_for(s.files.payload)) {
                const auto size = fs::file_size(f, fec);
                if (!fec) s.bytes += size;
            }
            stages.push_back(std::move(s));
        } else if (name.ends_with(kPartialSuffix)) {
            const std::string stem = name.substr(0, name.size() - kPartialSuffix.size());
            if (is_stage_stem(stem)) partials.push_back(stem);
        }
    }
    std::vector<fs::path> removed;
    // The checkpoint first: from then on no job finds the stage, and one copying its partial
    // already holds the file open.
    auto remove = [&](const fs::path& p) {
        std::error_code rec;
        if (fs::remove(p, rec)) removed.push_back(p);
    };
    // Latest use first; from the first stage that does not fit, every older one goes.
    std::sort(stages.begin(), stages.end(),
              [](const Stage& a, const Stage& b) { return a.used > b.used; });
    std::uintmax_t kept = 0;
    bool full = false;
    for (const Stage& s : stages) {
        full = full || kept + s.bytes > max_bytes;
        if (!full) {
            kept += s.bytes;
            continue;
        }
        remove(s.files.checkpoint);
        for (const auto& f : store::partial_files_for(s.files.payload)) remove(f);
    }
    // A store copies the partial and saves the checkpoint at once: a partial alone since before
    // `orphaned_before` belongs to a store that a kill cut short.
    for (const auto& stem : partials) {
        const SeriesIvPrefix f = stage_files(cache, stem);
        std::error_code tec;
        const auto written = fs::last_write_time(store::partial_path_for(f.payload), tec);
        if (!tec && written < orphaned_before && !fs::exists(f.checkpoint, tec))
            for (const auto& p : store::partial_files_for(f.payload)) remove(p);
    }
    return removed;
}

}  // namespace demlab::run
