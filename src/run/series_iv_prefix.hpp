#pragma once
// Series IV's stored prefix. Every condition of a Series IV test shares the uniform stage up to
// gamma_o; the first run to reach its end stores the state there (a checkpoint and the partial
// payload, in the assembly cache), and later conditions of the same spec branch from it instead
// of running the stage again.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "store/checkpoint_file.hpp"

namespace demlab::run {

struct SeriesIvPrefix {
    std::filesystem::path checkpoint;  ///< <cache>/prefix-<key>.ckpt
    std::filesystem::path payload;     ///< <cache>/prefix-<key>.h5 (its partial is stored)
};

/// The key: the spec without the condition, the increment, the label and the thread count, and
/// the code version (a branch must equal a run from scratch of this build).
std::string series_iv_prefix_key(const nlohmann::json& canonical_spec);

SeriesIvPrefix series_iv_prefix(const std::filesystem::path& cache, const std::string& key);

/// The stored prefix's checkpoint, with its partial payload copied to `payload`'s partial path;
/// empty when none is stored, or it is unreadable or of another state version.
std::optional<store::CheckpointFile> reuse_series_iv_prefix(const SeriesIvPrefix& prefix,
                                                            const std::filesystem::path& payload,
                                                            std::uint32_t state_version);

/// Stores a prefix: `partial` (committed at `checkpoint`'s row counts) and then `checkpoint`, each
/// replaced atomically, so that a kill at any instant leaves a whole prefix or none to reuse.
void store_series_iv_prefix(const SeriesIvPrefix& prefix, const std::filesystem::path& partial,
                            const store::CheckpointFile& checkpoint);

}  // namespace demlab::run
