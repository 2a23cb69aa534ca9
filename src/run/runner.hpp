#pragma once
// The one entry point that runs an experiment: used by `demlab run` (in-process), by demlabd's
// worker threads and by the Slurm executor. It knows nothing about HTTP or SQLite.

#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>

namespace demlab::run {

/// Progress of a running job, reported every few hundred steps.
struct Progress {
    double fraction = 0.0;           ///< 0..1 of the planned steps
    double strain = 0.0;             ///< current cell shear strain (or the driving measure)
    std::int64_t step = 0;           ///< steps done
    std::int64_t planned_steps = 0;  ///< steps planned (estimate for servo-driven stages)
    double eta_s = 0.0;              ///< seconds to go, estimated from the recent rate
    double particle_steps_per_s = 0.0;
    std::string stage;  ///< "assembly", "shear", "increment", ...
    /// The cell's shear strain γ and σ21 (p0) at the reported step, so that a client can draw
    /// the stress-strain curve while the run goes on. Empty while the packing is made.
    std::optional<double> gamma, sigma21;
};

/// Seconds to go at `fraction` done, from the wall time `elapsed_s` spent since the run's first
/// step at `fraction_at_start` (not 0 after a resume). Only the stepping counts: the time spent
/// making the packing before it said nothing about the shear's rate. 0 while nothing is known.
double estimate_eta_s(double elapsed_s, double fraction, double fraction_at_start);

/// Host hooks. Implementations must be thread-safe: the runner calls them from its own thread.
class Control {
  public:
    virtual ~Control() = default;
    virtual void on_progress(const Progress& p) = 0;
    /// Polled every few hundred steps; when true the runner checkpoints and throws Cancelled.
    virtual bool cancel_requested() const = 0;
    /// Something the operator should know that does not stop the run (a checkpoint refused, so
    /// the run starts again from scratch). Default: ignored.
    virtual void on_notice(const std::string& message) { (void)message; }
};

/// Why a run stopped early. `user` errors (bad spec, unstable numerics, limits) must not be
/// retried; `system` errors (I/O, out of memory) may be.
enum class ErrorKind { user, system };

class RunError : public std::runtime_error {
  public:
    RunError(std::string code, std::string message, ErrorKind kind)
        : std::runtime_error(std::move(message)), code_(std::move(code)), kind_(kind) {}
    const std::string& code() const { return code_; }  ///< stable code from proto/problems.md
    ErrorKind kind() const { return kind_; }

  private:
    std::string code_;
    ErrorKind kind_;
};

/// Thrown after a cancel request was honoured (a checkpoint has been written).
class Cancelled : public std::runtime_error {
  public:
    Cancelled() : std::runtime_error("cancelled") {}
};

struct Options {
    std::filesystem::path
        payload;  ///< final HDF5 path; written as payload + ".partial", renamed at the end
    std::filesystem::path checkpoint;  ///< checkpoint file; empty = payload + ".ckpt"
    std::filesystem::path
        assembly_cache;  ///< directory of cached assemblies (<hash>.h5 + <hash>.json); empty = none
    int threads = 1;     ///< threads for the force loop (results do not depend on it)
    bool resume = true;  ///< resume from an existing checkpoint if one matches the spec hash
    std::int64_t max_steps = 0;      ///< refuse runs planned longer than this (0 = no limit)
    std::int64_t max_particles = 0;  ///< refuse assemblies larger than this (0 = no limit)
    /// A generation checkpoints after this many wall seconds (0: never by time) or DEM steps
    /// (0: the spec's numerics.checkpoint_interval), whichever comes first.
    double generation_checkpoint_s = 10.0;
    std::int64_t generation_checkpoint_steps = 0;
};

/// The checkpoint file a run of `options` writes and resumes from: options.checkpoint, or the
/// payload's path + ".ckpt".
std::filesystem::path checkpoint_path(const Options& options);

struct Result {
    nlohmann::json summary;  ///< key metrics (peak sigma21/p0, strain at peak, ...), provenance
    std::filesystem::path payload;  ///< the final HDF5 file
    std::int64_t steps = 0;
    double wall_time_s = 0.0;
};

/// The sigma22 servo's per-step gain (dem::CellControl::gain) for the spec's numerics.servo_gain
/// at a time-step fraction. servo_gain is the fraction of the stress error corrected per step at
/// the default fraction 0.1; it is scaled with the step so that the servo's time constant,
/// (0.1 / servo_gain) contact times, is the same whatever the step. A per-step gain kept fixed
/// made the servo three times slower in physical time at fraction 0.3, and sigma22 lagged its
/// target about three times as much under dilatancy (docs/physics.md). Capped at 1, deadbeat.
double servo_gain_per_step(double servo_gain, double time_step_fraction);

/// Runs one experiment given its canonical JSON spec (as produced by demlab::spec). Throws RunError
/// or Cancelled. Deterministic: the same spec (seed included) gives the same payload datasets.
Result execute(const nlohmann::json& canonical_spec, const Options& options, Control& control);

}  // namespace demlab::run
