#pragma once
// A loading schedule: the cell shear A(t) and the profile amplitude B(t) of one request, advanced
// step by step along its series' plan (series.hpp), with the driving measure lambda that outputs
// and progress are indexed by, and its checkpointed state.

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "protocol/series.hpp"
#include "protocol/series_iv.hpp"

namespace demlab::protocol {

class Loading {
  public:
    /// l2_start: cell height at gamma = 0 (sets the wave number, so B from Gamma for Series III).
    Loading(const LoadingParams& params, double l2_start);

    const LoadingParams& params() const { return params_; }
    const SeriesPlan& plan() const { return *plan_; }
    bool constrained() const { return plan_->constrained(); }
    /// Stage: 0 = main (I–III) or uniform stage of IV, 1 = the increment of IV.
    int stage() const { return state_.stage; }
    bool done() const { return done_; }
    /// Driving measure: gamma (I, II, IV stage 0), Gamma (III), fraction of the increment (IV, 1).
    double lambda() const { return state_.lambda; }
    double lambda_end() const { return plan_->lambda_end(params_, state_.stage); }
    /// Fraction of the whole schedule done, 0..1.
    double fraction() const;
    /// Total time the schedule takes (for step planning).
    double duration() const { return plan_->duration(params_, wave_number()); }

    /// Rates for the next step: dA/dt and the target B and dB/dt.
    double shear_rate() const { return shear_rate_; }
    double B() const { return state_.B; }
    double B_rate() const { return B_rate_; }
    /// Imposed shear of the cell relative to the reference (A - A_ref).
    double A() const { return state_.A; }
    /// Advances the schedule by dt (after a step); moves to the next stage when one ends.
    void advance(double dt, double l2_now);
    /// Whether a stage whose driving measure has reached `lambda` is over at `lambda_end`: the
    /// one test advance() ends a stage by (a last step may fall short by rounding).
    static bool reaches_end(double lambda, double lambda_end) {
        return lambda >= lambda_end * (1.0 - 1e-12);
    }

    std::vector<double> save() const;
    void restore(std::span<const double> state);
    /// A branch restored from a uniform stage stored by another request of a series with an
    /// increment stage: the state was saved on entering the increment, with that request's (dA,
    /// dB). Recomputes the increment from this schedule's own parameters. Throws std::logic_error
    /// unless the increment has just begun.
    void restart_increment();

    /// The wave number 2 pi n / l2 at gamma = 0 and, for Series IV, this schedule's increment
    /// (dA, dB, reading levels) as Table 1 defines it whether or not the run is a hold.
    double wave_number() const { return 2.0 * M_PI * params_.n / l2_start_; }
    Increment increment() const { return series_iv_increment(params_, wave_number()); }
    /// The largest |dgamma| the increment gives any level: 0 for a hold, |dA| for a uniform
    /// control.
    double increment_peak_strain() const {
        if (params_.hold) return 0.0;
        return params_.uniform_control ? std::abs(increment().dA)
                                       : increment().peak_strain(wave_number());
    }

  private:
    void enter_stage(int stage);

    LoadingParams params_;
    const SeriesPlan* plan_;
    double l2_start_;
    ScheduleState state_{};
    bool done_ = false;
    double shear_rate_ = 0.0, B_rate_ = 0.0;
    Increment inc_{};
    double A_at_stage_ = 0.0, B_at_stage_ = 0.0;
};

}  // namespace demlab::protocol
