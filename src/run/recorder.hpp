#pragma once
// What a run writes into its payload, and when: global time series every timeseries_interval of
// the driving measure, per-slice profiles every profile_interval, snapshots at listed values.
// Only the requested outputs are computed.

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "dem/simulation.hpp"
#include "measure/profiles.hpp"
#include "protocol/body_force_controller.hpp"
#include "protocol/loading.hpp"
#include "run/void_cell_recorder.hpp"
#include "spec/experiment_spec.hpp"
#include "store/payload_writer.hpp"

namespace demlab::run {

/// Scalars shared by the outputs of one instant.
struct Instant {
    std::int64_t step = 0;
    double time = 0.0;
    double gamma = 0.0;   ///< cell shear since the reference (A - A_ref)
    double lambda = 0.0;  ///< driving measure of the loading
    int stage = 0;
    double A = 0.0, B = 0.0;
    int n = 0;
    double phi = 0.0;
};

class Recorder {
  public:
    Recorder(const spec::ExperimentSpec& spec, store::PayloadWriter& writer);
    /// Creates the tables (idempotent: a resumed payload keeps its rows).
    void create_tables();

    /// Writes the outputs that are due at this instant; returns true if any was written.
    bool record_due(const dem::Simulation& sim, const Instant& now,
                    const protocol::BodyForceController* controller, bool force_profile = false);
    /// Whether record_due would write anything at this driving measure and stage (without
    /// force_profile): the same tests, nothing written.
    bool due_at(double lambda, int stage) const;
    void write_profile(const dem::Simulation& sim, const Instant& now,
                       const protocol::BodyForceController* controller);
    void write_snapshot(const dem::Simulation& sim, const Instant& now, int index);
    /// Writes the void cells of a pending increment cut short by the end of the run.
    void finish(const dem::Simulation& sim, const Instant& now);

    /// Peak sigma21 of the time series so far and where it was, for the summary.
    double peak_sigma21() const { return peak_sigma21_; }
    double gamma_at_peak() const { return gamma_at_peak_; }
    double max_tracking_error() const { return max_tracking_error_; }
    double last_tracking_error() const { return last_tracking_error_; }
    /// The same at the body-force controller's nodes (the constraint's own RVE scale).
    double max_node_tracking_error() const { return max_node_tracking_error_; }
    double last_node_tracking_error() const { return last_node_tracking_error_; }
    /// End of the current stage's driving measure (tracking is judged over its last 80%).
    void set_lambda_end(double v) { lambda_end_ = v; }
    /// Series IV, resuming a uniform stage that a request with a smaller gamma_o stored: judges
    /// the stage's rows so far against this request's end (`lambda_end`), as a run from scratch
    /// would have judged them: the worst tracking errors are taken over the last 80 % of it.
    void judge_uniform_stage_against(double lambda_end);
    double max_slab_residual() const { return max_slab_residual_; }
    /// Series IV: mean sigma21 over the reading levels in the last profile.
    double last_reading_sigma21() const { return last_reading_sigma21_; }
    /// Series IV: the reading-level sigma21 at the end of the uniform stage (NaN before).
    double baseline_sigma21() const { return baseline_sigma21_; }
    /// Series IV: the reading-level sigma21 of the current state, without writing a row (a branch
    /// from a stored uniform stage measures its own baseline: its reading levels may differ).
    double measure_reading_sigma21(const dem::Simulation& sim, const Instant& now) const;
    void set_baseline_sigma21(double v) { baseline_sigma21_ = v; }
    void set_reading_levels(double sin_theta, bool all) {
        reading_sin_ = sin_theta;
        reading_all_ = all;
    }

    std::vector<double> save() const;
    void restore(std::span<const double> state);

  private:
    static constexpr double kDueEps = 1e-12;  // an output is due this close before its level
    bool timeseries_due(double lambda) const;
    bool profile_due(double lambda) const;
    bool snapshot_due(double lambda, int stage) const;
    /// Whether a row at `lambda` counts towards the worst tracking errors of a stage ending at
    /// `lambda_end` (beyond the particle-scale noise of an RVE mean: its last 80 %).
    static bool judged(double lambda, double lambda_end) { return lambda >= 0.2 * lambda_end; }

    double reading_sigma21(const measure::SliceProfiles& p, const Instant& now) const;
    void write_timeseries(const dem::Simulation& sim, const Instant& now,
                          const protocol::BodyForceController* controller);

    const spec::ExperimentSpec& spec_;
    store::PayloadWriter& w_;
    double next_timeseries_ = 0.0;
    double next_profile_ = 0.0;
    int last_stage_ = 0;
    std::size_t next_snapshot_ = 0;
    double peak_sigma21_ = -1e300, gamma_at_peak_ = 0.0;
    double max_tracking_error_ = 0.0, max_slab_residual_ = 0.0, last_tracking_error_ = 0.0;
    double max_node_tracking_error_ = 0.0, last_node_tracking_error_ = 0.0;
    double lambda_end_ = 0.0;
    double last_reading_sigma21_ = 0.0;
    double baseline_sigma21_ = std::numeric_limits<double>::quiet_NaN();
    double reading_sin_ = 0.0;
    bool reading_all_ = true;
    // Series IV: (lambda, tracking, node tracking) of each uniform-stage row, so that a request
    // with a larger gamma_o that continues this stage can judge them against its own end.
    const bool keeps_uniform_rows_;
    std::vector<double> uniform_rows_;
    VoidCellRecorder voids_;
};

}  // namespace demlab::run
