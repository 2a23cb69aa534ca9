// Shear far beyond the paper's strains on a tiny packing: the cell's offset passes the sheared
// seam several times (the basis is reduced each time), particles cross it many times, and the
// servo, the contacts and the body-force constraint must not notice.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "tiny_packing.hpp"

using namespace demlab;

namespace {
// I = 5e-3 (d = rho = p0 = 1): fast enough for seconds of run time, still a dense flow.
constexpr double kRate = 5e-3;
// Dense flow: fluctuation speeds of a few gamma_dot D50; 100 gamma_dot^2 per particle (speeds up
// to ~13 gamma_dot D50) separates that from a blow-up by orders of magnitude.
constexpr double kFlowKe = 100.0 * kRate * kRate;
// Lattice seeds far apart (the golden-ratio step): nearby seeds start the LCG alike.
std::uint32_t ensemble_seed(int k) { return 12345u + static_cast<std::uint32_t>(k) * 0x9E3779B9u; }

double median(std::vector<double> v) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
    return v[v.size() / 2];
}

/// A dense flow at I = 5e-3 to gamma_max on the tiny packing of a lattice seed.
test::CaseRun flow(const std::string& series, std::uint32_t seed, double gamma_max,
                   double timeseries_interval, double profile_interval) {
    auto s = test::tiny_spec(series, 6, 12, seed);
    s["loading"]["gamma_max"] = gamma_max;
    s["loading"]["rate"] = {{"strain_rate", kRate}};
    s["outputs"] = {{"timeseries_interval", timeseries_interval},
                    {"profile_interval", profile_interval},
                    {"slices", 8}};
    return test::run_case("series_" + series + "_flow_" + std::to_string(seed), s);
}

/// The figures judged on the ensemble's medians, one entry per packing.
struct EnsembleFigures {
    std::vector<double> peak_ke, run_median_ke, worst_sigma22, mean_sigma22;
    void add(const test::StabilityFigures& f, const test::Timeseries& t) {
        peak_ke.push_back(f.max_ke_per_particle);
        run_median_ke.push_back(median(t.kinetic_energy) / test::kTinyParticles);
        worst_sigma22.push_back(f.worst_sigma22_rel);
        mean_sigma22.push_back(f.mean_sigma22_rel);
    }
};
}  // namespace

// The free dense flow to gamma = 2, judged on an ensemble for the reason given below for Series II.
// Over the first 35 seeds (2026-12-22): peak KE per particle median 0.0016, 90th percentile 0.0025,
// largest 0.0032; run-median KE median 1.7e-4, largest 2.2e-4; worst sigma22 row median 0.15, 90th
// percentile 0.19, largest 0.26; mean sigma22 error largest 0.006; stress ratio 0.21-0.33. The
// single packing this test judged before sat at its bound's 90th percentile.
TEST(StabilityLargeStrain, SeriesIShearsToTheSchemaMaximumWithoutDrift) {
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    EnsembleFigures e;
    for (int k = 0; k < 7; ++k) {
        const std::uint32_t seed = ensemble_seed(k);
        const auto run = flow("I", seed, 2.0, 0.01, 0.5);
        EXPECT_NEAR(run.result.summary["gamma_final"].get<double>(), 2.0, 1e-3);
        const auto f = test::stability_figures(run.series, lim);
        ASSERT_TRUE(f.finite) << "packing " << seed;
        ASSERT_GT(f.rows, 100u);
        EXPECT_LT(f.max_overlap, lim.max_overlap) << "packing " << seed;
        EXPECT_LT(f.max_ke_per_particle, 100.0 * kFlowKe) << "packing " << seed << ": blow-up";
        EXPECT_LT(f.worst_sigma22_rel, 0.5) << "packing " << seed << ": servo lost";
        EXPECT_LT(f.mean_sigma22_rel, 0.02) << "packing " << seed;  // its mean is held
        // Critical state: the stress ratio of a flowing frictional packing, mu_eff ~ 0.2-0.4 in 2D.
        double mean_ratio = 0.0;
        const std::size_t rows = run.series.sigma21.size();
        for (std::size_t q = rows / 2; q < rows; ++q)
            mean_ratio += run.series.sigma21[q] / -run.series.sigma22[q];
        mean_ratio /= static_cast<double>(rows - rows / 2);
        EXPECT_GT(mean_ratio, 0.1) << "packing " << seed;
        EXPECT_LT(mean_ratio, 0.6) << "packing " << seed;
        e.add(f, run.series);
    }
    // 72 disks in dense flow: sigma22 fluctuates by ~10-20 % from row to row, its mean is held.
    EXPECT_LT(median(e.run_median_ke), 0.1 * kFlowKe);
    EXPECT_LT(median(e.peak_ke), kFlowKe);
    EXPECT_LT(median(e.worst_sigma22), 0.2);
    EXPECT_LT(median(e.mean_sigma22), 0.01);
    RecordProperty("median_peak_ke_per_particle", std::to_string(median(e.peak_ke)));
    RecordProperty("median_worst_sigma22_rel", std::to_string(median(e.worst_sigma22)));
}

// The constrained dense flow is chaotic: a change of round-off alone (the order of the
// controller's sums, the rebuild test) redraws each packing's peak kinetic energy from a wide
// distribution. Over the first 35 lattice seeds, a6926e0 / this code (2026-12-22):
//   peak KE per particle    median 0.0030 / 0.0029, 90th percentile 0.0075 / 0.0064,
//                           largest 0.011 / 0.014; Series I: median 0.0012, largest 0.0048
//   run-median KE           median 3.6e-4 / 3.7e-4, 90th percentile 5.1e-4 / 5.3e-4
//   worst sigma22 row       median 0.13 / 0.14, 90th percentile 0.21 / 0.20
//   mean sigma22 error      median 0.007 / 0.008, largest 0.016 / 0.019
// One packing judged on its peaks against the dense-flow limits (the test before) passed or failed
// by chance. So the flow is judged on an ensemble: its typical state on medians over seven
// packings (each bound near or above the 90th percentile, so that a median of seven crosses it by
// chance less than 1 % of the time), every member against what a blow-up or a lost servo does.
TEST(StabilityLargeStrain, SeriesIiHoldsTheUniformProfileToHalfAStrain) {
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    EnsembleFigures e;
    for (int k = 0; k < 7; ++k) {
        const std::uint32_t seed = ensemble_seed(k);
        const auto run = flow("II", seed, 0.5, 0.005, 0.25);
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
        e.add(f, run.series);
        std::printf(
            "packing %u: peak KE per particle %.3g, run median %.3g, worst sigma22 row "
            "%.3f, mean sigma22 error %.4f\n",
            seed, e.peak_ke.back(), e.run_median_ke.back(), e.worst_sigma22.back(),
            e.mean_sigma22.back());
    }
    // The typical dense flow: fluctuation speeds of a few gamma_dot D50, peaks of ~10-20.
    EXPECT_LT(median(e.run_median_ke), 0.25 * kFlowKe);
    EXPECT_LT(median(e.peak_ke), 3.0 * kFlowKe);
    EXPECT_LT(median(e.worst_sigma22), 0.2);
    EXPECT_LT(median(e.mean_sigma22), 0.02);
    RecordProperty("median_peak_ke_per_particle", std::to_string(median(e.peak_ke)));
    RecordProperty("median_run_median_ke_per_particle", std::to_string(median(e.run_median_ke)));
    RecordProperty("median_worst_sigma22_rel", std::to_string(median(e.worst_sigma22)));
}
