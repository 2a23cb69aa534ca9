#pragma once
// Series IV's stored prefix. Every condition of a Series IV test shares the uniform stage up to
// gamma_o; the first run to reach its end stores the state there (a checkpoint and the partial
// payload, in the assembly cache), and later conditions of the same spec branch from it instead
// of running the stage again.
//
// Requests that differ only in gamma_o share the stage too, up to the smaller gamma_o: nothing
// the stage does before its end depends on where it ends (the schedule, the controller, the
// outputs; the worst tracking errors are judged again, Recorder::judge_uniform_stage_against).
// So a run also stores a point of the stage one step before that step ends it (taken where a
// checkpoint is, at the end of a step's outputs), and a request with a larger gamma_o continues
// from the latest point it has not passed instead of running the stage from zero.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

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
/// empty when none is stored, or it is unreadable, of another state version or not `usable`.
std::optional<store::CheckpointFile> reuse_series_iv_prefix(
    const SeriesIvPrefix& prefix, const std::filesystem::path& payload, std::uint32_t state_version,
    const std::function<bool(const store::CheckpointFile&)>& usable = {});

/// The key of the uniform stage shared across gamma_o: the prefix key's spec without gamma_o.
std::string series_iv_uniform_key(const nlohmann::json& canonical_spec);

/// The point of that stage stored at `step` (steps since the experiment began):
/// <cache>/uniform-<key>-<step, 12 digits>.ckpt and the partial of <...>.h5.
SeriesIvPrefix series_iv_uniform_point(const std::filesystem::path& cache, const std::string& key,
                                       std::int64_t step);

/// The points of `key` stored in `cache` (their checkpoints exist), latest first.
std::vector<std::pair<std::int64_t, SeriesIvPrefix>> series_iv_uniform_points(
    const std::filesystem::path& cache, const std::string& key);

/// Stores a prefix: `partial` (committed at `checkpoint`'s row counts) and then `checkpoint`, each
/// replaced atomically, so that a kill at any instant leaves a whole prefix or none to reuse.
void store_series_iv_prefix(const SeriesIvPrefix& prefix, const std::filesystem::path& partial,
                            const store::CheckpointFile& checkpoint);

/// Bounds the disk the stored stages take. Their keys hold the code version, so an upgraded
/// build never reads the old ones again, and a stage of a spec no one runs again is never read
/// either: without a bound the cache only grows (about 4 MB a stage at 10,020 disks).
///
/// Removes the least recently used stored stages (prefixes and uniform-stage points, each its
/// checkpoint and partial payload) of `cache` until those left take at most `max_bytes`. Last
/// use is the checkpoint's modification time, which a reuse refreshes. Also removes the partial
/// of a store that a kill cut short (no checkpoint beside it) once it predates `orphaned_before`.
/// Safe beside running jobs: a job copies a stage when it starts and never reads it again, and
/// one that finds the stage gone, or loses it halfway through the copy, runs the stage itself.
/// Returns the files removed.
std::vector<std::filesystem::path> trim_series_iv_stages(
    const std::filesystem::path& cache, std::uintmax_t max_bytes,
    std::filesystem::file_time_type orphaned_before);

}  // namespace demlab::run
