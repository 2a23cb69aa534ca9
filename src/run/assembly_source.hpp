#pragma once
// Where a run's initial packing comes from: generated (and cached by content hash, so the
// 10,020-disk packing is made once per parameter set), a stored one by id, or an imported file.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "assembly/generator.hpp"
#include "spec/experiment_spec.hpp"

namespace demlab::run {

struct PreparedAssembly {
    dem::Simulation sim;      ///< at rest at p0, reference set, the spec's friction
    std::string id;           ///< content hash (64 hex) of what made it
    nlohmann::json metadata;  ///< stats: particles, void ratio, coordination, kn/p0, ...
    bool from_cache = false;
    /// Generation steps a checkpoint had kept (the generation resumed from it); 0: none.
    std::int64_t generation_steps_resumed = 0;
};

/// When a generation saves its checkpoint (<cache>/<id>.gen.ckpt), from which a kill, a restart
/// or a drain goes on: after `every_s` seconds of wall time, after `every_steps` DEM steps (each
/// when > 0), and when the generation is stopped (a cancel, a drain).
struct GenerationCheckpointing {
    double every_s = 10.0;
    std::int64_t every_steps = 0;
};

/// The checkpoint of the generation of packing `id` in `cache`.
std::filesystem::path generation_checkpoint_path(const std::filesystem::path& cache,
                                                 const std::string& id);

/// The lock (store::FileLock) a generation of packing `id` holds while it makes and stores it.
std::filesystem::path packing_lock_path(const std::filesystem::path& cache, const std::string& id);

/// Removes the generation checkpoint of packing `id` unless a generation holds its lock (one
/// making it now, in any process); true when a file was removed. For the host, which knows
/// whether any job still needs the packing.
bool remove_idle_generation_checkpoint(const std::filesystem::path& cache, const std::string& id);

/// Removes what a killed generation leaves in `cache` besides its checkpoint: the lock file and
/// the partial packing of a store cut short, of packings that no generation holds; returns them.
std::vector<std::filesystem::path> remove_idle_packing_leftovers(
    const std::filesystem::path& cache);

/// Largest |offset| of the sheared seam (D50) that the spec's loading reaches on a cell l1 x l2:
/// the cell shear A of the schedule times l2, at most l1 / 2 (the basis is then reduced).
/// Series III does not shear the cell; Series IV's increment adds dA (condition 3: s / k^2).
double planned_seam_offset(const spec::ExperimentSpec& spec, double l1, double l2);

/// Whether a cell of l1 x l2 keeps every periodic image beyond the pair cut-off c through the
/// planned shear (the neighbour search needs l1 >= 2c (1 + |offset| / l2) and l2 >= 2c); a 5%
/// margin on c covers the servo's change of l2. Empty when it does, else the requirement as text.
std::string cell_fit_problem(const spec::ExperimentSpec& spec, double l1, double l2, double c);

/// Content hash of the parameters that determine a generated assembly.
std::string generated_assembly_id(const spec::ExperimentSpec& spec);

/// The cache id of an imported assembly equilibrated with the spec's material: "import-" and a
/// hash of the file's content and everything that shapes the state its equilibration ends in (not
/// the thread count, which changes no bit). Its equilibration checkpoints under this id as a
/// generation does (generation_checkpoint_path), and the host's cache hygiene treats both alike.
std::string imported_assembly_key(const spec::ExperimentSpec& spec);

/// Builds, loads or imports the assembly of `spec`. The cache directory (may be empty: no cache)
/// holds <id>.h5 (particles and the full DEM state) and <id>.json (metadata), and while a packing
/// is being made its generation checkpoint (see GenerationCheckpointing): a generation resumes
/// from it and ends with the packing an uninterrupted one makes, to the bit. One generation of a
/// packing runs at a time (packing_lock_path): another caller waits, calling `progress` with
/// the stage "waiting for another job's generation" (which may throw Cancelled), and then loads
/// the stored packing. An imported packing of more than max_particles disks (0: no limit) is
/// refused before its equilibration. Throws RunError, Cancelled (from `progress`), store::Error
/// (a checkpoint not written, a lock not taken).
PreparedAssembly prepare_assembly(
    const spec::ExperimentSpec& spec, const std::filesystem::path& cache, int threads,
    const std::function<void(const std::string&, std::int64_t)>& progress,
    std::int64_t max_particles = 0, const GenerationCheckpointing& checkpointing = {});

}  // namespace demlab::run
