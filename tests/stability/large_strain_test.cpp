// Shear far beyond the paper's strains on a tiny packing: the cell's offset passes the sheared
// seam several times (the basis is reduced each time), particles cross it many times, and the
// servo, the contacts and the body-force constraint must not notice.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <vector>

#include "tiny_packing.hpp"

using namespace demlab;

namespace {
// I = 5e-3 (d = rho = p0 = 1): fast enough for seconds of run time, still a dense flow.
constexpr double kRate = 5e-3;
// Dense flow: fluctuation speeds of a few gamma_dot D50; 100 gamma_dot^2 per particle (speeds up
// to ~13 gamma_dot D50) separates that from a blow-up by orders of magnitude.
constexpr double kFlowKe = 100.0 * kRate * kRate;
}  // namespace

TEST(StabilityLargeStrain, SeriesIShearsToTheSchemaMaximumWithoutDrift) {
    auto s = test::tiny_spec("I");
    s["loading"]["gamma_max"] = 2.0;
    s["loading"]["rate"] = {{"strain_rate", kRate}};
    s["outputs"] = {{"timeseries_interval", 0.01}, {"profile_interval", 0.5}, {"slices", 8}};
    const auto run = test::run_case("series_I_gamma2", s);
    EXPECT_NEAR(run.result.summary["gamma_final"].get<double>(), 2.0, 1e-3);
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    // 72 disks in dense flow: sigma22 fluctuates by ~10% from row to row, its mean is held.
    lim.sigma22_rel_tol = 0.3;
    lim.sigma22_mean_tol = 0.02;
    lim.ke_per_particle = kFlowKe;
    test::expect_stable(run.series, lim);
    // Critical state: the stress ratio of a flowing frictional packing, mu_eff ~ 0.2-0.4 in 2D.
    double mean_ratio = 0.0;
    const std::size_t rows = run.series.sigma21.size();
    for (std::size_t k = rows / 2; k < rows; ++k)
        mean_ratio += run.series.sigma21[k] / -run.series.sigma22[k];
    mean_ratio /= static_cast<double>(rows - rows / 2);
    EXPECT_GT(mean_ratio, 0.1);
    EXPECT_LT(mean_ratio, 0.6);
    RecordProperty("mean_stress_ratio", std::to_string(mean_ratio));
}

// The constrained dense flow is chaotic: a change of round-off alone (the order of the
// controller's sums) redraws each packing's peak kinetic energy from a wide distribution. Over the
// first 35 lattice seeds below, with the controller summing serially (a6926e0) / per block (now):
//   peak KE per particle    median 0.0030 / 0.0027, 90th percentile 0.0075 / 0.0071,
//                           largest 0.011 / 0.012; Series I: median 0.0012, largest 0.0048
//   run-median KE           median 3.6e-4 / 3.1e-4, 90th percentile 5.1e-4 / 4.6e-4
//   worst sigma22 row       median 0.13 / 0.13, 90th percentile 0.21 / 0.20
//   mean sigma22 error      median 0.007 / 0.009, largest 0.016 / 0.016
// One packing judged on its peaks against the dense-flow limits (the test before) passed or failed
// by chance. So the flow is judged on an ensemble: its typical state on medians over seven
// packings (each bound near or above the 90th percentile, so that a median of seven crosses it by
// chance less than 1 % of the time), every member against what a blow-up or a lost servo does.
TEST(StabilityLargeStrain, SeriesIiHoldsTheUniformProfileToHalfAStrain) {
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    std::vector<double> peak_ke, run_median_ke, worst_sigma22, mean_sigma22;
    auto median = [](std::vector<double> v) {
        std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
        return v[v.size() / 2];
    };
    for (int k = 0; k < 7; ++k) {
        // Lattice seeds far apart (the golden-ratio step): nearby seeds start the LCG alike.
        const std::uint32_t seed = 12345u + static_cast<std::uint32_t>(k) * 0x9E3779B9u;
        auto s = test::tiny_spec("II", 6, 12, seed);
        s["loading"]["gamma_max"] = 0.5;
        s["loading"]["rate"] = {{"strain_rate", kRate}};
        s["outputs"] = {{"timeseries_interval", 0.005}, {"profile_interval", 0.25}, {"slices", 8}};
        const auto run = test::run_case("series_II_gamma05_" + std::to_string(seed), s);
        const auto f = test::stability_figures(run.series, lim);
        ASSERT_TRUE(f.finite) << "packing " << seed;
        ASSERT_GT(f.rows, 50u);
        // Blow-up: overlaps grow and the energy runs away by orders of magnitude.
        EXPECT_LT(f.max_overlap, lim.max_overlap) << "packing " << seed;
        EXPECT_LT(f.max_ke_per_particle, 100.0 * kFlowKe) << "packing " << seed;
        EXPECT_LT(f.mean_sigma22_rel, 0.05) << "packing " << seed << ": servo lost";
        // The constraint keeps every slice on the uniform line: error relative to |A| l2.
        EXPECT_LT(run.result.summary["max_tracking_error"].get<double>(), 0.05)
            << "packing " << seed;
        peak_ke.push_back(f.max_ke_per_particle);
        run_median_ke.push_back(median(run.series.kinetic_energy) / test::kTinyParticles);
        worst_sigma22.push_back(f.worst_sigma22_rel);
        mean_sigma22.push_back(f.mean_sigma22_rel);
        std::printf(
            "packing %u: peak KE per particle %.3g, run median %.3g, worst sigma22 row "
            "%.3f, mean sigma22 error %.4f\n",
            seed, peak_ke.back(), run_median_ke.back(), worst_sigma22.back(), mean_sigma22.back());
    }
    // The typical dense flow: fluctuation speeds of a few gamma_dot D50, peaks of ~10-20.
    EXPECT_LT(median(run_median_ke), 0.25 * kFlowKe);
    EXPECT_LT(median(peak_ke), 3.0 * kFlowKe);
    EXPECT_LT(median(worst_sigma22), 0.2);
    EXPECT_LT(median(mean_sigma22), 0.02);
    RecordProperty("median_peak_ke_per_particle", std::to_string(median(peak_ke)));
    RecordProperty("median_run_median_ke_per_particle", std::to_string(median(run_median_ke)));
    RecordProperty("median_worst_sigma22_rel", std::to_string(median(worst_sigma22)));
}
