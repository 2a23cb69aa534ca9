// Shear far beyond the paper's strains on a tiny packing: the cell's offset passes the sheared
// seam several times (the basis is reduced each time), particles cross it many times, and the
// servo, the contacts and the body-force constraint must not notice.
#include <gtest/gtest.h>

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

TEST(StabilityLargeStrain, SeriesIiHoldsTheUniformProfileToHalfAStrain) {
    auto s = test::tiny_spec("II");
    s["loading"]["gamma_max"] = 0.5;
    s["loading"]["rate"] = {{"strain_rate", kRate}};
    s["outputs"] = {{"timeseries_interval", 0.005}, {"profile_interval", 0.25}, {"slices", 8}};
    const auto run = test::run_case("series_II_gamma05", s);
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    lim.sigma22_rel_tol = 0.2;
    lim.sigma22_mean_tol = 0.02;
    lim.ke_per_particle = kFlowKe;
    test::expect_stable(run.series, lim);
    // The constraint keeps every slice on the uniform line: error relative to |A| l2.
    EXPECT_LT(run.result.summary["max_tracking_error"].get<double>(), 0.05);
}
