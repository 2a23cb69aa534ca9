#include "run/series_iv_prefix.hpp"

#include <stdexcept>

#include "spec/sha256.hpp"
#include "store/atomic_file.hpp"
#include "store/payload_writer.hpp"
#include "version/code_version.hpp"

namespace demlab::run {

std::string series_iv_prefix_key(const nlohmann::json& canonical) {
    nlohmann::json c = canonical;
    c["loading"].erase("condition");
    c["loading"].erase("increment");
    c.erase("label");
    c["numerics"].erase("threads");
    return spec::sha256_hex(std::string("series-iv-prefix-1:") + code_version() + ":" + c.dump());
}

SeriesIvPrefix series_iv_prefix(const std::filesystem::path& cache, const std::string& key) {
    return {cache / ("prefix-" + key + ".ckpt"), cache / ("prefix-" + key + ".h5")};
}

std::optional<store::CheckpointFile> reuse_series_iv_prefix(const SeriesIvPrefix& prefix,
                                                            const std::filesystem::path& payload,
                                                            std::uint32_t state_version) {
    if (!std::filesystem::exists(prefix.checkpoint) ||
        !std::filesystem::exists(store::partial_path_for(prefix.payload)))
        return std::nullopt;
    try {
        auto stored = store::load_checkpoint(prefix.checkpoint);
        if (stored && stored->version != state_version)
            throw std::runtime_error("stored prefix has an older state layout");
        if (!stored) return std::nullopt;  // removed since the test above
        // The payload's own leftovers (a journal of its last partial) must not touch the copy.
        for (const auto& f : store::partial_files_for(payload)) std::filesystem::remove(f);
        store::copy_file_atomically(store::partial_path_for(prefix.payload),
                                    store::partial_path_for(payload));
        return stored;
    } catch (const std::exception&) {
        return std::nullopt;
    }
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
