#pragma once
// The loading paths of Series I–IV as a schedule of the cell shear A(t) and the profile amplitude
// B(t), with the driving measure lambda that outputs and progress are indexed by.
//
//  I    A advances at the rate, no body forces (free localisation).
//  II   as I, plus the body-force constraint with B = 0 (uniform, no bands or microbands).
//  III  A held, B = -Gamma l2 / (2 pi n) with the peak strain Gamma advancing: the ratios
//       gamma'/gamma and gamma''/gamma stay fixed at every level (proportional loading).
//  IV   as II to gamma_o, then a small increment (dA, dB) of one of Table 1's conditions, chosen so
//       that the other measures stay stationary at the levels where the response is read.

#include <cmath>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

namespace demlab::protocol {

enum class Series { I, II, III, IV };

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

/// Increments (dA, dB) of a Series IV condition for wave number k = 2 pi n / l2.
struct Increment {
    double dA = 0.0, dB = 0.0;
    /// Where the response is read: phase theta = k x2 - phi with sin(theta) = sin_theta
    /// (conditions 2, 4, 5: sin = 0; condition 3: sin = +1; condition 1: everywhere).
    double sin_theta = 0.0;
    /// Largest |dgamma| anywhere in the cell, |dA| + |dB| k: the increment runs in the time this
    /// takes at the loading rate, so no level is sheared faster than the requested (quasi-static)
    /// rate. Conditions 2 and 3 strain the levels away from the reading ones by up to 1/k and
    /// 2/k^2 times the driving increment: about 10x and 200x at n = 2 on the 10,020-disk cell, the
    /// factors by which they ran faster than the rate while the time was size / rate.
    double peak_strain(double k) const;
};
Increment series_iv_increment(const LoadingParams& p, double k);

/// What a Series IV condition imposes at its reading levels (Table 1): dgamma, |dgamma'| D50 and
/// dgamma'' D50^2 there, from series_iv_increment (they do not depend on the wave number).
struct ReadingIncrement {
    double dgamma = 0.0, dgamma_p = 0.0, dgamma_pp = 0.0;
};
ReadingIncrement reading_increment(const LoadingParams& p);

/// Whether a slice centred at phase theta lies on a reading level of sin(theta) = sin_theta: within
/// half_width (half a slice, pi n / slices) of such a level, judged on the phase. Near sin = 1 a
/// test on sin itself (|sin - 1| < sin(half_width)) takes in ~sqrt(4 half_width) radians, where
/// condition 3's dgamma = dA (1 - sin) is no longer stationary.
bool on_reading_level(double theta, double sin_theta, double half_width);

class Loading {
  public:
    /// l2_start: cell height at gamma = 0 (sets B from Gamma for Series III).
    Loading(const LoadingParams& params, double l2_start);

    const LoadingParams& params() const { return params_; }
    bool constrained() const { return params_.series != Series::I; }
    /// Stage: 0 = main (I–III) or uniform stage of IV, 1 = the increment of IV.
    int stage() const { return stage_; }
    bool done() const { return done_; }
    /// Driving measure: gamma (I, II, IV stage 0), Gamma (III), fraction of the increment (IV, 1).
    double lambda() const { return lambda_; }
    double lambda_end() const;
    /// Fraction of the whole schedule done, 0..1.
    double fraction() const;
    /// Total time the schedule takes (for step planning).
    double duration() const;

    /// Rates for the next step: dA/dt and the target B and dB/dt.
    double shear_rate() const { return shear_rate_; }
    double B() const { return B_; }
    double B_rate() const { return B_rate_; }
    /// Imposed shear of the cell relative to the reference (A - A_ref).
    double A() const { return A_; }
    /// Advances the schedule by dt (after a step); moves to the next stage when one ends.
    void advance(double dt, double l2_now);

    std::vector<double> save() const;
    void restore(std::span<const double> state);
    /// Series IV branch restored from a uniform stage stored by another condition: the state was
    /// saved on entering the increment, with that condition's (dA, dB). Recomputes the increment
    /// from this schedule's own parameters. Throws std::logic_error unless the increment has just
    /// begun.
    void restart_increment();

    /// Series IV: the wave number 2 pi n / l2 at gamma = 0 and this schedule's increment (dA, dB,
    /// reading levels), as Table 1 defines it whether or not the run is a hold.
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
    double l2_start_;
    int stage_ = 0;
    bool done_ = false;
    double lambda_ = 0.0;
    double A_ = 0.0, B_ = 0.0;
    double shear_rate_ = 0.0, B_rate_ = 0.0;
    double stage_time_ = 0.0, stage_duration_ = 0.0;
    Increment inc_{};
    double A_at_stage_ = 0.0, B_at_stage_ = 0.0;
};

}  // namespace demlab::protocol
