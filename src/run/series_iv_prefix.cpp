#include "run/series_iv_prefix.hpp"

#include <stdexcept>

#include "spec/sha256.hpp"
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
        std::filesystem::copy_file(store::partial_path_for(prefix.payload),
                                   store::partial_path_for(payload),
                                   std::filesystem::copy_options::overwrite_existing);
        return stored;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

}  // namespace demlab::run
