// G^ep,+ against Series II's curve (paper §5.3.2: "simply the slope of the stress-strain curve"):
// the slope of the curve at each γo (SeriesII::slope_at_gamma_o) is the tangent of a known curve,
// and the claim that compares it with condition 1+ agrees when they match and not when G^ep,+ is
// off by what subtracting a hold from continued loading added (+15…+27 p0 on 10,020 disks).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "reproduce/claims.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {
namespace {

// σ21/p0 = a γ − b γ², sampled at (i + ½) h so that no sample sits on a window's edge: a window's
// samples are then symmetric about its centre, where the least-squares slope of a quadratic is
// its tangent, a − 2 b γ.
PayloadData peaked_run(double a, double b, double h, double gamma_max) {
    PayloadData r;
    r.summary = nlohmann::json::object();
    for (int i = 0; (i + 0.5) * h < gamma_max; ++i) {
        const double g = (i + 0.5) * h;
        r.gamma.push_back(g);
        r.sigma21.push_back(a * g - b * g * g);
        r.volumetric_strain.push_back(0.0);
    }
    return r;
}

TEST(LoadingModulus, SeriesTwoSlopeIsTheTangentAtEachGammaOAndAtTheWindowCentreAtTheEnd) {
    ScaleSettings s = settings_for(Scale::full);
    ASSERT_GE(s.gamma_o.size(), 2u);
    const double h = 1e-4, b = 1000.0;
    // Two packings: peaks at 3 % and 2.5 %.
    const std::vector<PayloadData> runs = {peaked_run(60.0, b, h, s.gamma_max_ii),
                                           peaked_run(50.0, b, h, s.gamma_max_ii)};
    const SeriesII ii = measure_series_ii(runs, s);
    ASSERT_EQ(ii.slope_at_gamma_o.size(), s.gamma_o.size());
    for (const StageSlope& x : ii.slope_at_gamma_o) {
        SCOPED_TRACE(x.gamma_o);
        // The window is clipped at the run's end, where it measures the tangent at its centre.
        const double centre = std::min(x.gamma_o, s.gamma_max_ii - k_stage_slope_half_width / 2);
        const double tangent_1 = 60.0 - 2 * b * centre, tangent_2 = 50.0 - 2 * b * centre;
        EXPECT_EQ(x.slope.n, 2);
        EXPECT_NEAR(x.slope.mean, (tangent_1 + tangent_2) / 2, 1e-9);
        EXPECT_NEAR(x.slope.standard_error, 5.0, 1e-9);  // half the difference of two samples
        ASSERT_NE(stage_slope_at(ii, x.gamma_o), nullptr);
    }
    EXPECT_EQ(stage_slope_at(ii, 0.0123), nullptr);
}

Claim loading_claim(double shift) {
    Measurements m;
    const double levels[] = {0.01, 0.02, 0.03};
    const double curve[] = {10.0, 0.0, -2.0};
    for (int k = 0; k < 3; ++k) {
        m.series_ii.slope_at_gamma_o.push_back({levels[k], {curve[k], 1.0, 2}});
        analysis::Table2Row row;
        row.gamma_o = levels[k];
        row.G_plus = {curve[k] + 1.0 + shift, 1.5, 2};
        m.series_iv.rows.push_back(row);
    }
    const auto claims = compare_with_paper(m, settings_for(Scale::full));
    const auto it = std::find_if(claims.begin(), claims.end(), [](const Claim& c) {
        return c.quantity.starts_with("G^ep,+ (Series IV");
    });
    EXPECT_NE(it, claims.end());
    return it == claims.end() ? Claim{} : *it;
}

TEST(LoadingModulus, TheClaimAgreesWhenConditionOnePlusFollowsTheCurveOnly) {
    const Claim match = loading_claim(0.0);
    EXPECT_NEAR(match.value, 1.0, 1e-12);
    // Per level √(1.5² + 1²); three independent levels pooled.
    EXPECT_NEAR(match.standard_error, std::sqrt(3 * 3.25) / 3, 1e-12);
    EXPECT_EQ(match.samples, 6);
    EXPECT_EQ(match.verdict, Verdict::agrees);
    const Claim held = loading_claim(20.0);  // a hold subtracted from continued loading
    EXPECT_NEAR(held.value, 21.0, 1e-12);
    EXPECT_EQ(held.verdict, Verdict::disagrees);
    // Without Series II there is nothing to compare: not measured, not a zero.
    Measurements none;
    analysis::Table2Row row;
    row.gamma_o = 0.01;
    row.G_plus = {3.0, 1.0, 2};
    none.series_iv.rows.push_back(row);
    const auto claims = compare_with_paper(none, settings_for(Scale::full));
    const auto it = std::find_if(claims.begin(), claims.end(), [](const Claim& c) {
        return c.quantity.starts_with("G^ep,+ (Series IV");
    });
    ASSERT_NE(it, claims.end());
    EXPECT_EQ(it->verdict, Verdict::not_measured);
}

}  // namespace
}  // namespace demlab::reproduce
