// Series III and IV at their edges: a short wavelength with a large amplitude, and a Series IV
// increment taken from the reference state (gamma_o = 0, a phase where gamma = 0).
#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include "measure/bin_average.hpp"
#include "stability_checks.hpp"

using namespace demlab;

TEST(StabilitySinusoid, SeriesIiiShortWavelengthLargeAmplitude) {
    auto s = test::example("series_III_n8");
    s["loading"]["gamma_max"] = 0.1;  // 20x the example: B = Gamma l2 / (2 pi n) ~ 0.05 D50
    s["loading"]["rate"] = {{"inertial_number", 3e-3}};
    s["outputs"] = {{"timeseries_interval", 1e-3}, {"profile_interval", 0.05}, {"slices", 32}};
    // A wavelength of 3.3 D50: nodes every 0.5 D50 (6.6 per period) rather than 3.4 at the default.
    s["numerics"] = {{"body_force", {{"node_spacing", 0.5}}}};
    const auto run = test::run_case("series_III_n8_large", s);
    // The servo's worst single row is a chaotic extreme: over ten phases of this case (2026-12-22)
    // it ranged 0.020-0.031 (median 0.026), and a change of round-off alone moved this phase from
    // 0.025 to 0.031. The 95th percentile of the rows ranged 0.019-0.024, the mean 0.010-0.015.
    // So the hold is judged on the 95th percentile; the worst row only against a lost servo.
    test::StabilityLimits lim;
    lim.sigma22_rel_tol = 0.06;
    lim.sigma22_mean_tol = 0.02;  // the servo lags the dilatancy of the sinusoid by ~1%
    test::expect_stable(run.series, lim);
    {
        const auto& t = run.series.sigma22;
        std::vector<double> rel;
        for (std::size_t k = static_cast<std::size_t>(lim.settle_fraction * t.size()); k < t.size();
             ++k)
            rel.push_back(std::abs(t[k] / lim.sigma22 - 1.0));
        std::sort(rel.begin(), rel.end());
        const double p95 =
            rel[static_cast<std::size_t>(0.95 * static_cast<double>(rel.size() - 1))];
        EXPECT_LT(p95, 0.03) << "95th percentile of |sigma22 / target - 1| over the rows";
        RecordProperty("sigma22_rel_p95", std::to_string(p95));
    }
    EXPECT_LT(run.result.summary["max_slab_residual"].get<double>(), 1e-12);
    // Slices of ~12 disks carry non-affine noise of ~0.3 B at Gamma = 0.1 (the worst slice,
    // final_tracking_error); the mode itself, projected over all slices, must have amplitude B.
    auto r = store::PayloadReader::open(test::scratch_path("series_III_n8_large"));
    const auto u = r.read("/profiles/u1_fluct");
    const auto x2 = r.read("/profiles/x2").data;
    const double B = r.read("/profiles/B").data.back();
    const auto rows = static_cast<std::size_t>(u.dims[0]), m = static_cast<std::size_t>(u.dims[1]);
    const double h = x2[(rows - 1) * m + 1] - x2[(rows - 1) * m];
    const double k = 2.0 * M_PI * 8 / (h * static_cast<double>(m));
    double c = 0.0, sn = 0.0;
    for (std::size_t j = 0; j < m; ++j) {
        const double th = k * x2[(rows - 1) * m + j];
        c += u.data[(rows - 1) * m + j] * std::cos(th);
        sn += u.data[(rows - 1) * m + j] * std::sin(th);
    }
    const double norm =
        2.0 / static_cast<double>(m) / measure::box_average_factor(8, static_cast<int>(m));
    EXPECT_GT(std::abs(B), 0.04);
    RecordProperty("mode_amplitude_over_B", std::to_string(c * norm / B));
    RecordProperty("final_tracking_error", run.result.summary["final_tracking_error"].dump());
    EXPECT_NEAR(c * norm / B, 1.0, 0.1);
    EXPECT_NEAR(sn * norm / B, 0.0, 0.1);
}

TEST(StabilitySinusoid, SeriesIvIncrementFromTheReferenceState) {
    auto s = test::example("series_IV_condition1_unloading");
    s["loading"]["gamma_o"] = 0.0;
    s["loading"]["increment"] = {{"sign", 1}, {"size", 1e-3}};
    s["loading"]["rate"] = {{"inertial_number", 1e-3}};
    const auto run = test::run_case("series_IV_gamma_o_0", s);
    const auto& sum = run.result.summary;
    for (const auto& [key, v] : sum.items()) {
        if (v.is_number()) {
            EXPECT_TRUE(std::isfinite(v.get<double>())) << key;
        }
    }
    // The baseline is the reference state itself, where sigma21 ~ 0: loading by dgamma = 1e-3
    // raises it by about G dgamma (G ~ 100-300 p0 at small strain).
    ASSERT_TRUE(sum.contains("dsigma21")) << sum.dump();
    EXPECT_NEAR(sum["reading_sigma21_baseline"].get<double>(), 0.0, 0.01);
    RecordProperty("dsigma21", sum["dsigma21"].dump());
    EXPECT_GT(sum["dsigma21"].get<double>(), 0.02);
    EXPECT_LT(sum["dsigma21"].get<double>(), 0.5);
}
