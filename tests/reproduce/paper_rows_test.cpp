// The claim rows of stop 36 on synthetic data with known answers (no runs): the looped σ21
// contours of Fig. Gammap_3, the first gradient's effect on the initial stiffness (§5.3.1),
// Series I's stress change over an interval (§6.2.1) and the 1D band model with a campaign's
// moduli (§6.2.2).
#include <gtest/gtest.h>

#include <cmath>

#include "reproduce/measure_parts.hpp"
#include "reproduce/scale.hpp"

namespace demlab::reproduce {
namespace {

// One Series III run of shape n whose slices load proportionally with |γ'D50/γ| = ratios[j]
// (γ''/γ = −k², γ up to g_end) and σ21 = stress(γ, |γ'/γ|).
template <class Stress>
PayloadData sinusoid_run(int n, const std::vector<double>& ratios, double g_end, int rows,
                         Stress stress) {
    PayloadData r;
    r.spec = {{"loading", {{"n", n}, {"phi", 0.0}}}};
    const double k = 2 * M_PI * n / 128.0;
    for (double ratio : ratios) {
        SliceHistory h;
        for (int i = 0; i <= rows; ++i) {
            const double g = g_end * i / rows;
            h.gamma.push_back(g);
            h.gamma_p.push_back(ratio * g);
            h.gamma_pp.push_back(-k * k * g);
            h.sigma21.push_back(stress(g, ratio));
            h.dilation.push_back(0.0);
        }
        r.slices.push_back(std::move(h));
    }
    return r;
}

// σ21 = P(r) (2x − x²), x = γ/0.02: each proportional path peaks at P(r) = 0.62 − 0.1 r and has
// softened below 0 by γ = 5 %. The levels that close are those between the steepest path's
// peak and the highest peak.
TEST(PaperRows, LoopedContoursLieBetweenTheSteepestPathsPeakAndTheHighestPeak) {
    const std::vector<double> ratios = {0.05, 0.15, 0.25, 0.35, 0.45, 0.6, 0.8, 1.2};
    const auto peaked = [](double g, double r) {
        const double x = g / 0.02;
        return (0.62 - 0.1 * r) * (2 * x - x * x);
    };
    ScaleSettings s = settings_for(Scale::tiny);
    s.gamma_max_iii = 0.05;
    SeriesII none;
    const auto iii = measure_series_iii(
        {sinusoid_run(8, ratios, 0.05, 200, peaked), sinusoid_run(2, {0.05}, 0.05, 200, peaked)},
        none, s);
    EXPECT_EQ(iii.loop_n, 8);  // the largest shape only
    EXPECT_EQ(iii.loop_bins, 8);
    ASSERT_EQ(iii.loop_level_high.n, 1) << iii.why_not_loops;
    EXPECT_NEAR(iii.loop_level_high.mean, 0.62 - 0.1 * 0.05, 1e-3);
    EXPECT_NEAR(iii.loop_level_low.mean, 0.62 - 0.1 * 1.2, 1e-3);
    // A path still at its peak at the end of its reach leaves no level closed.
    const auto rising = [](double g, double r) { return (0.62 - 0.1 * r) * g / 0.05; };
    const auto open = measure_series_iii({sinusoid_run(8, ratios, 0.05, 200, rising)}, none, s);
    EXPECT_EQ(open.loop_level_high.n, 0);
    EXPECT_NE(open.why_not_loops.find("no level closes"), std::string::npos) << open.why_not_loops;
}

// G' = 250 p0 at γ' ≈ 0 and 240 p0 at 0.1 <= |γ'D50/γ| < 0.4: the change is −4 % on every shape
// that has both; slices beyond 0.4 stay out.
TEST(PaperRows, TheFirstGradientsEffectOnTheInitialStiffnessIsReadWithinEachShape) {
    ScaleSettings s = settings_for(Scale::tiny);
    const auto stiffness = [](double g, double r) {
        return (r < 0.1 ? 250.0 : r < 0.4 ? 240.0 : 100.0) * g;
    };
    std::vector<PayloadData> runs;
    for (int n : {4, 8})
        runs.push_back(
            sinusoid_run(n, {0.0, 0.05, 0.2, 0.3, 0.6}, 2 * s.small_strain_limit, 40, stiffness));
    const auto ss = measure_small_strain({}, runs, s);
    ASSERT_EQ(ss.first_gradient_effect.n, 2) << ss.why_not_first_gradient;
    EXPECT_EQ(ss.first_gradient_shapes, 2);
    EXPECT_NEAR(ss.first_gradient_effect.mean, 240.0 / 250.0 - 1.0, 1e-9);
    // Without slices at moderate gradients there is nothing to compare.
    const auto flat = measure_small_strain(
        {}, {sinusoid_run(8, {0.0, 0.05}, 2 * s.small_strain_limit, 40, stiffness)}, s);
    EXPECT_EQ(flat.first_gradient_effect.n, 0);
    EXPECT_FALSE(flat.why_not_first_gradient.empty());
}

// A linear softening σ21 = 0.5 − 2γ sampled every 1e-4 with an alternating jitter: the change
// over 0.5 % is −0.01 (the window means cancel the jitter); beyond the run it is NaN.
TEST(PaperRows, SeriesIsStressChangeIsTheDifferenceOfWindowMeans) {
    std::vector<double> g, s;
    for (int i = 0; i <= 400; ++i) {
        g.push_back(1e-4 * i);
        s.push_back(0.5 - 2.0 * g.back() + (i % 2 ? 0.003 : -0.003));
    }
    EXPECT_NEAR(stress_change(g, s, 0.020, 0.005), -0.01, 1e-9);
    EXPECT_TRUE(std::isnan(stress_change(g, s, 0.036, 0.005)));
}

SeriesII series_ii_with_slope(double slope) {
    SeriesII ii;
    for (int i = 0; i <= 300; ++i) {
        ii.sigma21.gamma.push_back(1e-4 * i);
        ii.sigma21.mean.push_back(0.1 + slope * 1e-4 * i);
    }
    return ii;
}

SeriesIV table2_with(double G_minus, double B2_plus, double B2_minus, double B1_zero,
                     double B1_plus, double B1_minus) {
    SeriesIV iv;
    for (double gamma_o : {0.01, 0.015, 0.02}) {
        analysis::Table2Row r;
        r.gamma_o = gamma_o;
        r.G_minus = {G_minus, 1.0, 2};
        r.B2_plus = {B2_plus, 1.0, 2}, r.B2_minus = {B2_minus, 1.0, 2};
        r.B1_zero = {B1_zero, 1.0, 2};
        r.B1_plus_control = {B1_plus, 1.0, 2}, r.B1_minus_control = {B1_minus, 1.0, 2};
        iv.rows.push_back(r);
    }
    return iv;
}

// With the paper's own moduli the model says what §6.2.2 says: no band core while G^ep,+ > 0
// (k² = 3 / −16 < 0), a band with a weak zone. With a positive B2^ep,− (as the full campaign's
// packings measured) k² > 0: a loading core is harmonic, a band needs no softening.
TEST(PaperRows, TheBandModelWithThePapersModuliNeedsSofteningAndWithAPositiveB2MinusDoesNot) {
    const ScaleSettings s = settings_for(Scale::full);
    const auto paper =
        measure_band_model(series_ii_with_slope(3.0), table2_with(100, -100, -16, -14, -3, -11), s);
    ASSERT_TRUE(paper.why_not.empty()) << paper.why_not;
    EXPECT_NEAR(paper.G_plus, 3.0, 1e-9);
    EXPECT_NEAR(paper.core_k2.mean, 3.0 / -16.0, 1e-9);
    EXPECT_GT(paper.weak_zone_peak_to_mean.mean, 5.0);
    const auto positive =
        measure_band_model(series_ii_with_slope(0.8), table2_with(85, -96, 31, -28, -2.9, -0.6), s);
    EXPECT_NEAR(positive.core_k2.mean, 0.8 / 31.0, 1e-9);
    EXPECT_NEAR(positive.B1_zero, -28, 1e-12);
    // Without Series II there is no loading modulus to use.
    const auto none = measure_band_model(SeriesII{}, table2_with(100, -100, -16, -14, -3, -11), s);
    EXPECT_EQ(none.core_k2.n, 0);
    EXPECT_FALSE(none.why_not.empty());
}

}  // namespace
}  // namespace demlab::reproduce
