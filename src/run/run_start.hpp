#pragma once
// Where a run starts: a checkpoint of this spec and build, a stored Series IV uniform stage that
// another condition of the same prefix made, a point of that stage that a request with a smaller
// gamma_o stored, or a packing (cached, generated or imported).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "dem/simulation.hpp"
#include "run/checkpoint_state.hpp"
#include "run/runner.hpp"
#include "run/series_iv_prefix.hpp"
#include "spec/experiment_spec.hpp"
#include "store/checkpoint_file.hpp"
#include "store/payload_writer.hpp"

namespace demlab::run {

// Raised whenever the packed state, or what produces it, changes: a checkpoint or a stored Series
// IV prefix of another version is not resumed (it would not continue as an uninterrupted run of
// this build). What each version changed: docs/payload-format.md, "Checkpoint state versions".
inline constexpr std::uint32_t kStateVersion = 8;

struct RunStart {
    std::optional<store::CheckpointFile> resume;  ///< set when the run continues a saved state
    bool prefix_reused = false;                   ///< resume is a stored Series IV prefix
    std::string prefix;                           ///< the Series IV prefix key ("" otherwise)
    SeriesIvPrefix stored_prefix;
    /// Series IV with a uniform stage: the key of that stage shared across gamma_o ("" otherwise),
    /// and the point of it that resume is (its step since the experiment began; 0 for none).
    std::string uniform_key;
    std::int64_t uniform_point_step = 0;
    /// The run continues a stage that another request stored (its prefix or a point of it).
    bool continues_stored_stage() const { return prefix_reused || uniform_point_step > 0; }
    std::optional<dem::Simulation> sim;
    std::optional<store::PayloadWriter> writer;  ///< reopened partial when resuming
    UnpackedState state;                         ///< of resume
    std::string assembly_id;
    nlohmann::json assembly_meta;
};

/// Generation's progress: (stage, steps done); throws Cancelled to stop it.
using GenerationProgress = std::function<void(const std::string&, std::int64_t)>;

/// Finds the start of a run: resumes a matching checkpoint (a torn or unusable one is dropped,
/// with a notice), reuses a stored Series IV prefix, or prepares the packing.
RunStart find_start(const nlohmann::json& canonical_spec, const spec::ExperimentSpec& spec,
                    const std::string& hash, const Options& options,
                    const std::filesystem::path& ckpt_path, int threads, Control& control,
                    const GenerationProgress& on_generation);

}  // namespace demlab::run
