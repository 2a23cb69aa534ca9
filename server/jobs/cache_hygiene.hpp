#pragma once
// What demlabd removes from the directories its jobs write (payloads/, checkpoints/, the
// assembly cache) that no job will read again: the generation checkpoint of a packing no job
// that will still run needs (a few MB at 10,020 disks, kept forever before), and what a kill
// left half-written (an atomic write's temporary, a packing's lock or partial store). Each is
// removed only when provably nobody is using it: docs/operations.md, "Crash consistency".

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "catalog/catalog.hpp"

namespace demlab::server::jobs {

/// The packing a job makes: the id of the one it generates (run::generated_assembly_id) or of
/// the import it equilibrates (run::imported_assembly_key), or "" for a stored packing or a spec
/// that does not parse.
std::string packing_of(const std::string& canonical_spec);

/// After job `job_id` (spec `canonical_spec`) ended cancelled or failed: removes the generation
/// checkpoint of its packing unless another job that will still run generates the same packing,
/// or a generation holds its lock. True when a file was removed.
bool discard_generation_checkpoint(catalog::Catalog& cat, const std::filesystem::path& cache,
                                   const std::string& job_id, const std::string& canonical_spec);

/// At start: removes from `cache` the lock files and partial stores of killed generations and,
/// with `checkpoints`, the generation checkpoints that no queued or running job needs; never a
/// packing's file while a generation holds its lock. Returns the paths removed.
std::vector<std::filesystem::path> sweep_assembly_cache(catalog::Catalog& cat,
                                                        const std::filesystem::path& cache,
                                                        bool checkpoints);

/// Keeps the stored Series IV stages (run::trim_series_iv_stages) of `cache` within `max_bytes`
/// (0: no bound), the least recently used going first; logs `cache.trimmed` when it removed
/// any. Called at start and after each job; never throws. Returns the paths removed.
std::vector<std::filesystem::path> trim_stage_cache(
    const std::filesystem::path& cache, std::uint64_t max_bytes,
    std::filesystem::file_time_type orphaned_before);

/// At start: removes the stray temporaries of atomic writes a kill cut short from `dirs`
/// (store::remove_stale_temporaries: written by a process no longer alive, before `before`).
std::vector<std::filesystem::path> sweep_stale_temporaries(
    const std::vector<std::filesystem::path>& dirs, std::filesystem::file_time_type before);

}  // namespace demlab::server::jobs
