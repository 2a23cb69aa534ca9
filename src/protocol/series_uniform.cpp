// Series I and II: the cell shear A advances at the rate and is the driving measure. II adds the
// body-force constraint that holds the profile uniform (B = 0): no bands, no microbands.

#include <algorithm>

#include "protocol/series_plans.hpp"

namespace demlab::protocol::plans {
namespace {

class UniformShear final : public SeriesPlan {
  public:
    explicit UniformShear(Series id, bool constrained) : id_(id), constrained_(constrained) {}
    Series id() const override { return id_; }
    bool constrained() const override { return constrained_; }
    bool has_wave() const override { return false; }
    std::string_view accuracy_scene() const override { return "uniform"; }

    StageRates stage_rates(const LoadingParams& p, int, double) const override {
        return {p.rate, 0.0, 0.0, {}};
    }
    double lambda(const LoadingParams&, const ScheduleState& s, double) const override {
        return s.A;
    }
    double lambda_end(const LoadingParams& p, int) const override { return p.gamma_max; }
    double duration(const LoadingParams& p, double) const override { return p.gamma_max / p.rate; }
    double fraction(const LoadingParams& p, const ScheduleState& s, double) const override {
        return std::min(1.0, s.lambda / p.gamma_max);
    }
    double largest_cell_shear(const LoadingParams& p, double) const override { return p.gamma_max; }

  private:
    Series id_;
    bool constrained_;
};

}  // namespace

const SeriesPlan& series_i() {
    static const UniformShear plan(Series::I, false);
    return plan;
}

const SeriesPlan& series_ii() {
    static const UniformShear plan(Series::II, true);
    return plan;
}

}  // namespace demlab::protocol::plans
