// Series III: proportional loading of the profile. The cell shear is held (A = 0) and the
// amplitude B = -Gamma l2 / (2 pi n) grows with the peak strain Gamma, the driving measure, so
// gamma'/gamma and gamma''/gamma stay fixed at every level.

#include <algorithm>
#include <cmath>

#include "protocol/series_plans.hpp"

namespace demlab::protocol::plans {
namespace {

class ProportionalProfile final : public SeriesPlan {
  public:
    Series id() const override { return Series::III; }
    bool constrained() const override { return true; }
    bool has_wave() const override { return true; }
    // Its cell-mean sigma21 is not the measure that matters (the slice-stress profile is), and
    // no calibration covers that profile yet.
    std::string_view accuracy_scene() const override { return ""; }

    StageRates stage_rates(const LoadingParams& p, int, double k) const override {
        return {0.0, -p.rate / k, 0.0, {}};  // Gamma = |B| k grows at the rate
    }
    double lambda(const LoadingParams&, const ScheduleState& s, double k) const override {
        return std::abs(s.B) * k;
    }
    double lambda_end(const LoadingParams& p, int) const override { return p.gamma_max; }
    double duration(const LoadingParams& p, double) const override { return p.gamma_max / p.rate; }
    double fraction(const LoadingParams& p, const ScheduleState& s, double) const override {
        return std::min(1.0, s.lambda / p.gamma_max);
    }
    double largest_cell_shear(const LoadingParams&, double) const override { return 0.0; }
};

}  // namespace

const SeriesPlan& series_iii() {
    static const ProportionalProfile plan;
    return plan;
}

}  // namespace demlab::protocol::plans
