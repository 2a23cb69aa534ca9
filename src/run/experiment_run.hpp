#pragma once
// One experiment from its start to its summary, in three parts that run::execute calls in
// order: the constructor makes the initial state (the packing or a saved state, the test's
// numerics, the loading, the body-force controller, the payload and its recorder), step_loop()
// advances the loading to its end (outputs, checkpoints, progress, cancel), finish() writes the
// final outputs and the summary. Not copyable or movable: the controller hook and the recorder
// refer into it.

#include <chrono>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "protocol/body_force_controller.hpp"
#include "protocol/loading.hpp"
#include "run/recorder.hpp"
#include "run/run_start.hpp"
#include "run/runner.hpp"
#include "run/test_setup.hpp"
#include "spec/experiment_spec.hpp"

namespace demlab::run {

class ExperimentRun {
  public:
    using Clock = std::chrono::steady_clock;

    /// `t0` is when the request began (the summary's wall time counts from it).
    ExperimentRun(const nlohmann::json& canonical_spec, spec::ExperimentSpec spec,
                  const Options& options, Control& control, Clock::time_point t0);
    ExperimentRun(const ExperimentRun&) = delete;
    ExperimentRun& operator=(const ExperimentRun&) = delete;

    /// Steps until the loading is done. Throws RunError (blow-up, a cell closing on its images)
    /// or, after checkpointing, Cancelled.
    void step_loop();
    /// The final profile, the summary, the payload finalized and the checkpoint removed.
    Result finish();

  private:
    // Wall seconds per phase (model only what a scene needs: where a run's time goes).
    struct Phases {
        double assembly = 0, stepping = 0, controller = 0, measurement = 0, checkpoints = 0;
    };

    void report_assembly(const std::string& stage, std::int64_t steps);
    void report_experiment(double rate_ps);
    void open_payload();
    void restore_or_write_initial_assembly();
    void install_controller();
    void record_start();
    void end_uniform_stage();
    bool uniform_point_due_at(const protocol::Loading& from) const;
    void store_uniform_point();
    bool pair_data_read_after(const protocol::Loading& next, std::int64_t ckpt_every) const;
    void poll();
    Instant instant() const;
    const protocol::BodyForceController* controller_or_null() const {
        return controller_ ? &*controller_ : nullptr;
    }
    store::CheckpointFile flushed_checkpoint();
    void checkpoint();

    // The request.
    const nlohmann::json& canonical_spec_;
    const spec::ExperimentSpec spec_;
    const Options& options_;
    Control& control_;
    const Clock::time_point t0_;
    const std::string hash_;
    const int threads_;
    const std::filesystem::path ckpt_path_;

    // The initial state.
    Phases phases_;
    const Clock::time_point start_began_;  // when the search for the start began
    RunStart start_;
    dem::Simulation& sim_;
    double rebuild_s_at_start_ = 0.0;
    std::int64_t rebuilds_at_start_ = 0;
    TestNumerics numerics_;
    std::optional<protocol::Loading> loading_;
    std::optional<protocol::BodyForceController> controller_;
    std::vector<std::string> warnings_;
    std::int64_t planned_ = 0;
    std::optional<Recorder> recorder_;
    // Step count of the packing when the experiment began: summaries and progress count from
    // it, so a resumed run reports what an uninterrupted one does.
    std::int64_t experiment_start_ = 0;
    std::vector<double> meta_part_;  // the packing's metadata, as a checkpoint part
    double a_ref_ = 0.0;             // the reference cell's shear

    // The step loop's bookkeeping.
    std::int64_t done_steps_ = 0;
    std::int64_t last_ckpt_ = 0;
    int stage_before_ = 0;
    Clock::time_point last_report_;
    std::int64_t last_report_step_ = 0;
    // Where the step loop began, for the ETA: the time making the packing is not the shear's.
    Clock::time_point loop_began_;
    double fraction_at_loop_start_ = 0.0;
};

}  // namespace demlab::run
