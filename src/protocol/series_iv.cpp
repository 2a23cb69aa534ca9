// Series IV: Series II's uniform shear to gamma_o (a stage that conditions, phases and holds of
// one packing share), then one of Table 1's increments, run in the time its largest strain takes
// at the loading rate. The driving measure is gamma in the uniform stage and the fraction of the
// increment done in the second.

#include "protocol/series_iv.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "protocol/series_plans.hpp"

namespace demlab::protocol {

Increment series_iv_increment(const LoadingParams& p, double k) {
    // At level x2 with theta = k x2 - phi: dgamma = dA - dB k sin, dgamma' = -dB k^2 cos,
    // dgamma'' = dB k^3 sin.
    Increment inc;
    const double s = p.size;
    switch (p.condition) {
        case 1:  // dgamma alone: uniform
            inc = {p.sign * s, 0.0, 0.0};
            break;
        case 2:  // |dgamma'| alone, read where sin = 0 (dgamma = dA = 0, dgamma'' = 0)
            inc = {0.0, s / (k * k), 0.0};
            break;
        case 3:  // dgamma'' alone, read where sin = 1 and cos = 0 (dgamma = dA - dB k = 0)
            inc.dB = p.sign * s / (k * k * k);
            inc.dA = inc.dB * k;
            inc.sin_theta = 1.0;
            break;
        case 4:  // dgamma > 0 with |dgamma'| = r dgamma, read where sin = 0
            inc = {s, p.gradient_ratio * s / (k * k), 0.0};
            break;
        case 5:  // dgamma < 0 with |dgamma'| = r |dgamma|
            inc = {-s, p.gradient_ratio * s / (k * k), 0.0};
            break;
        default:
            throw std::invalid_argument("loading.condition must be 1..5");
    }
    return inc;
}

ReadingIncrement reading_increment(const LoadingParams& p) {
    // At a reading level sin(theta) = s: dgamma = dA - dB k s, |dgamma'| = |dB| k^2 |cos|,
    // dgamma'' = dB k^3 s; with k = 1 the increment's own units are D50's.
    const Increment inc = series_iv_increment(p, 1.0);
    const double s = inc.sin_theta, c = std::sqrt(std::max(0.0, 1.0 - s * s));
    return {inc.dA - inc.dB * s, std::abs(inc.dB) * c, inc.dB * s};
}

bool on_reading_level(double theta, double sin_theta, double half_width) {
    const double level = std::asin(sin_theta);  // and pi - level
    const double distance = std::min(std::abs(std::remainder(theta - level, 2.0 * M_PI)),
                                     std::abs(std::remainder(theta - (M_PI - level), 2.0 * M_PI)));
    return distance < half_width * (1.0 + 1e-9);  // both slices of a level that falls between two
}

namespace plans {
namespace {

class UniformThenIncrement final : public SeriesPlan {
  public:
    Series id() const override { return Series::IV; }
    bool constrained() const override { return true; }
    bool has_wave() const override { return true; }
    bool has_increment_stage() const override { return true; }
    std::string_view accuracy_scene() const override { return "uniform"; }  // its uniform stage

    // gamma_o = 0 starts inside the increment.
    int first_stage(const LoadingParams& p) const override { return p.gamma_o <= 0.0 ? 1 : 0; }
    int last_stage() const override { return 1; }
    StageRates stage_rates(const LoadingParams& p, int stage, double k) const override {
        if (stage == 0) return {p.rate, 0.0, 0.0, {}};
        StageRates r;
        r.increment = series_iv_increment(p, k);
        r.duration = r.increment.peak_strain(k) / p.rate;
        // A hold keeps the cell and the profile where the uniform stage left them.
        r.shear_rate = p.hold ? 0.0 : r.increment.dA / r.duration;
        r.B_rate = p.hold || p.uniform_control ? 0.0 : r.increment.dB / r.duration;
        return r;
    }
    double lambda(const LoadingParams&, const ScheduleState& s, double) const override {
        return s.stage == 0 ? s.A : std::min(1.0, s.stage_time / s.stage_duration);
    }
    double lambda_end(const LoadingParams& p, int stage) const override {
        return stage == 0 ? p.gamma_o : 1.0;
    }
    double duration(const LoadingParams& p, double k) const override {
        // A hold lasts as long as its condition's increment.
        const double inc = series_iv_increment(p, k).peak_strain(k) / p.rate;
        return p.gamma_o / p.rate + inc;
    }
    double fraction(const LoadingParams& p, const ScheduleState& s, double k) const override {
        const double t0 = p.gamma_o / p.rate;
        const double t = s.stage == 0 ? s.lambda / p.rate : t0 + s.stage_time;
        return std::min(1.0, t / duration(p, k));
    }
    double largest_cell_shear(const LoadingParams& p, double k) const override {
        return p.gamma_o + std::max(p.size, p.size / (k * k));
    }
};

}  // namespace

const SeriesPlan& series_iv() {
    static const UniformThenIncrement plan;
    return plan;
}

}  // namespace plans
}  // namespace demlab::protocol
