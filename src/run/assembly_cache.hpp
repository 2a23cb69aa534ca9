#pragma once
// What assembly_source.cpp and imported_assembly.cpp share, internal to src/run: the packing
// cache's files, and the checkpoints of a preparation (a generation, an import's equilibration).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "run/assembly_source.hpp"

namespace demlab::run::detail {

/// Writes <cache>/<id>.h5 (particles and the complete DEM state) and <id>.json (metadata).
void store_in_cache(const std::filesystem::path& cache, const std::string& id,
                    const dem::Simulation& sim, const nlohmann::json& meta);
/// The stored packing <cache>/<id>.h5, or nullopt when there is none or it cannot be read.
std::optional<PreparedAssembly> load_from_cache(const std::filesystem::path& cache,
                                                const std::string& id, int threads);

/// The frame's `version` for a generation state (the state itself carries the generator's own)
/// and for an import's equilibration (a dem::Simulation state).
inline constexpr std::uint32_t kGenerationCheckpointVersion = 1;
inline constexpr std::uint32_t kEquilibrationCheckpointVersion = 1;

/// A preparation checkpoint is resumed by the build that wrote it only: the packing's id names
/// the parameters, not the code that makes it. The frame's key: id@code version.
std::string preparation_key(const std::string& id);

/// The state in `file` when it is a checkpoint of this key and version; empty otherwise (none,
/// torn, corrupt, another build's).
std::vector<std::byte> stored_preparation(const std::filesystem::path& file, const std::string& key,
                                          std::uint32_t version);

/// Saves a preparation's state whenever `policy` says it is due, and always when it is stopping.
class PreparationSaver {
  public:
    PreparationSaver(std::filesystem::path file, std::string key, std::uint32_t version,
                     GenerationCheckpointing policy, std::int64_t steps_at_start = 0);
    /// Throws store::Error when the checkpoint cannot be written.
    void save_if_due(std::int64_t steps_run, bool stopping,
                     const std::function<std::vector<std::byte>()>& state);

  private:
    using Clock = std::chrono::steady_clock;
    std::filesystem::path file_;
    std::string key_;
    std::uint32_t version_;
    GenerationCheckpointing policy_;
    std::int64_t saved_steps_;
    Clock::time_point saved_time_ = Clock::now();
};

/// The imported packing of `spec`, equilibrated or from the cache, as prepare_assembly gives it.
PreparedAssembly import_assembly(const spec::ExperimentSpec& spec,
                                 const std::filesystem::path& cache, int threads,
                                 std::int64_t max_particles,
                                 const assembly::GenerateProgress& progress,
                                 const GenerationCheckpointing& checkpointing);

}  // namespace demlab::run::detail
