#pragma once
// What each series is, in one place: its loading plan (how the cell shear A and the profile
// amplitude B advance, stage by stage, and the driving measure lambda that outputs and progress
// are indexed by), whether body forces hold the profile, and the largest cell shear it plans the
// cell for. One plan per series, registered by name in series.cpp; the runner, the loading
// schedule and the cell planning ask the plan and never switch on the series.
//
//  I    A advances at the rate, no body forces (free localisation).
//  II   as I, plus the body-force constraint with B = 0 (uniform, no bands or microbands).
//  III  A held, B = -Gamma l2 / (2 pi n) with the peak strain Gamma advancing: the ratios
//       gamma'/gamma and gamma''/gamma stay fixed at every level (proportional loading).
//  IV   as II to gamma_o, then a small increment (dA, dB) of one of Table 1's conditions, chosen so
//       that the other measures stay stationary at the levels where the response is read
//       (series_iv.hpp).
//
// docs/architecture.md lists the files a new series touches.

#include <span>
#include <string_view>

#include "spec/series.hpp"

namespace demlab::protocol {

using Series = spec::Series;

struct LoadingParams {
    Series series = Series::I;
    double rate = 1e-4;           ///< driving strain rate (1/time)
    double gamma_max = 0.05;      ///< I–III: end of the driving measure
    int n = 1;                    ///< III/IV: wave number
    double phi = 0.0;             ///< III/IV: phase (rad)
    double gamma_o = 0.0;         ///< IV: strain of the uniform stage
    int condition = 1;            ///< IV: 1..5
    int sign = 1;                 ///< IV: conditions 1 and 3
    double size = 1e-3;           ///< IV: driving increment (dgamma, |dgamma'| D50, dgamma'' D50^2)
    double gradient_ratio = 0.4;  ///< IV: |dgamma'| D50 / dgamma for conditions 4 and 5
    bool hold = false;            ///< IV: the condition's control: its duration, dA = dB = 0
    /// IV, conditions 4 and 5: the control without the gradient: the condition's duration and
    /// dA, with dB = 0, so that dsigma21 less this run's is B1 |dgamma'| alone.
    bool uniform_control = false;
};

/// An increment (dA, dB) of the cell shear and the profile amplitude, and where its response is
/// read: phase theta = k x2 - phi with sin(theta) = sin_theta.
struct Increment {
    double dA = 0.0, dB = 0.0;
    double sin_theta = 0.0;
    /// Largest |dgamma| anywhere in the cell, |dA| + |dB| k: the increment runs in the time this
    /// takes at the loading rate, so no level is sheared faster than the requested (quasi-static)
    /// rate.
    double peak_strain(double k) const;
};

/// How a stage runs: the rates of A and B, how long it lasts where time (not lambda) ends it, and
/// the increment it applies (zero outside Series IV's increment).
struct StageRates {
    double shear_rate = 0.0, B_rate = 0.0;
    double duration = 0.0;
    Increment increment{};
};

/// Where a schedule is: the stage, the cell shear and amplitude, and the time spent in the stage.
struct ScheduleState {
    int stage = 0;
    double lambda = 0.0, A = 0.0, B = 0.0;
    double stage_time = 0.0, stage_duration = 0.0;
};

class SeriesPlan {
  public:
    virtual ~SeriesPlan() = default;
    virtual Series id() const = 0;
    std::string_view name() const { return spec::to_string(id()); }

    /// Body forces hold the mean displacement profile (every series but I).
    virtual bool constrained() const = 0;
    /// The imposed profile has a wave number: loading.n must be >= 1.
    virtual bool has_wave() const = 0;
    /// The schedule ends in an increment after a uniform stage that other requests can share
    /// (Series IV's stored prefix, reading levels and dsigma21 baseline).
    virtual bool has_increment_stage() const { return false; }
    /// The accuracy calibration (src/run/accuracy.cpp) that holds for its cell-mean sigma21, or
    /// "" where none does.
    virtual std::string_view accuracy_scene() const = 0;

    /// The stage the schedule starts in, and the last one.
    virtual int first_stage(const LoadingParams&) const { return 0; }
    virtual int last_stage() const { return 0; }
    /// How `stage` runs at wave number k (2 pi n / l2 at gamma = 0).
    virtual StageRates stage_rates(const LoadingParams& p, int stage, double k) const = 0;
    /// The driving measure in state s.
    virtual double lambda(const LoadingParams& p, const ScheduleState& s, double k) const = 0;
    /// Where lambda ends `stage`.
    virtual double lambda_end(const LoadingParams& p, int stage) const = 0;
    /// Total time the schedule takes (for step planning).
    virtual double duration(const LoadingParams& p, double k) const = 0;
    /// Fraction of the whole schedule done in state s (before its end), 0..1.
    virtual double fraction(const LoadingParams& p, const ScheduleState& s, double k) const = 0;
    /// The largest cell shear A the schedule reaches: the seam offset the cell is planned for.
    virtual double largest_cell_shear(const LoadingParams& p, double k) const = 0;
};

/// The plan of a series (every Series value has one).
const SeriesPlan& series_plan(Series s);
/// Every registered plan, in the schema's order.
std::span<const SeriesPlan* const> series_plans();

}  // namespace demlab::protocol
