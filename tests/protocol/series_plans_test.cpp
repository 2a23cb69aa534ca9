// The series' plans: the registry holds exactly the series the schema names, and each plan's
// schedule keeps its own promises (how long it lasts, how far it shears the cell, where its
// stages begin and end), which the runner's step budget and the cell's seam planning rely on.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "protocol/loading.hpp"
#include "protocol/series.hpp"
#include "spec/schemas.hpp"

using namespace demlab;
using protocol::LoadingParams;
using protocol::Series;

namespace {

// Every schedule the four plans are asked to run: each Table 1 condition with both signs, a hold
// and a uniform control, a Series IV increment from gamma_o = 0, two wave numbers.
std::vector<LoadingParams> schedules() {
    std::vector<LoadingParams> out;
    LoadingParams base;
    base.rate = 1e-3;
    base.gamma_max = 0.02;
    for (Series s : {Series::I, Series::II, Series::III}) {
        for (int n : {1, 3}) {
            LoadingParams p = base;
            p.series = s;
            p.n = n;
            out.push_back(p);
        }
    }
    for (int condition = 1; condition <= 5; ++condition) {
        for (int sign : {1, -1}) {
            for (double gamma_o : {0.0, 0.004}) {
                LoadingParams p = base;
                p.series = Series::IV;
                p.n = 2;
                p.gamma_o = gamma_o;
                p.condition = condition;
                p.sign = sign;
                p.size = 2e-3;
                out.push_back(p);
                p.hold = true;
                out.push_back(p);
                p.hold = false;
                p.uniform_control = condition >= 4;
                if (p.uniform_control) out.push_back(p);
            }
        }
    }
    return out;
}

std::string describe(const LoadingParams& p) {
    return "Series " + std::string(spec::to_string(p.series)) + " n " + std::to_string(p.n) +
           " condition " + std::to_string(p.condition) + " sign " + std::to_string(p.sign) +
           " gamma_o " + std::to_string(p.gamma_o) + (p.hold ? " hold" : "") +
           (p.uniform_control ? " uniform control" : "");
}

}  // namespace

TEST(SeriesPlans, TheSchemaNamesExactlyTheRegisteredSeries) {
    std::set<std::string> in_schema;
    for (const auto& name :
         spec::schema_json("experiment").at("properties").at("series").at("enum"))
        in_schema.insert(name.get<std::string>());
    std::set<std::string> registered;
    for (const protocol::SeriesPlan* plan : protocol::series_plans()) {
        registered.insert(std::string(plan->name()));
        const auto named = spec::series_named(plan->name());
        ASSERT_TRUE(named.has_value()) << plan->name();
        EXPECT_EQ(&protocol::series_plan(*named), plan) << plan->name();
    }
    EXPECT_EQ(in_schema, registered);
    EXPECT_FALSE(spec::series_named("V").has_value());
}

TEST(SeriesPlans, EachScheduleEndsInTheTimeAndWithinTheCellShearItPlansFor) {
    const double l2 = 120.0;
    for (const LoadingParams& p : schedules()) {
        SCOPED_TRACE(describe(p));
        protocol::Loading loading(p, l2);
        const protocol::SeriesPlan& plan = loading.plan();
        const double k = loading.wave_number();
        const double duration = loading.duration();
        ASSERT_GT(duration, 0.0);
        const double dt = duration / 4000.0;
        const double largest_shear = plan.largest_cell_shear(p, k);
        EXPECT_EQ(loading.stage(), plan.first_stage(p));
        EXPECT_EQ(loading.constrained(), plan.constrained());

        double previous_fraction = loading.fraction(), most_shear = 0.0, fastest = 0.0;
        std::vector<int> stages{loading.stage()};
        long steps = 0;
        while (!loading.done() && steps < 5000) {
            fastest = std::max(fastest, std::abs(loading.shear_rate()));
            loading.advance(dt, l2);
            ++steps;
            most_shear = std::max(most_shear, std::abs(loading.A()));
            if (loading.stage() != stages.back()) stages.push_back(loading.stage());
            EXPECT_GE(loading.fraction(), previous_fraction - 1e-12) << "step " << steps;
            previous_fraction = loading.fraction();
        }
        ASSERT_TRUE(loading.done()) << "not done after " << steps << " steps of duration/4000";
        // The runner budgets ceil(duration / dt) steps: the schedule must not need more.
        EXPECT_LE(steps, 4001);
        EXPECT_GE(steps, 3999);
        EXPECT_EQ(loading.fraction(), 1.0);
        EXPECT_EQ(stages.back(), plan.last_stage());
        EXPECT_GE(loading.lambda(), plan.lambda_end(p, plan.last_stage()) * (1.0 - 1e-9));
        // The cell is planned for this shear: the schedule must not go beyond it by more than the
        // last step of each stage overshoots.
        EXPECT_LE(most_shear, largest_shear + 2.0 * fastest * dt * (1.0 + 1e-9));
        EXPECT_EQ(loading.shear_rate(), 0.0);
        EXPECT_EQ(loading.B_rate(), 0.0);
    }
}
