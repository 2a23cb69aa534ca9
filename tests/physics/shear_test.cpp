// Quasi-static shear of a small dense packing at constant sigma22: servo accuracy, the Coulomb
// limit, seam crossings to large strain, and convergence with the strain rate.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "support/test_assembly.hpp"

using namespace demlab::dem;

namespace {
double shear_strain(const Simulation& sim, double a0) { return sim.cell().shear() - a0; }

// sigma21/p0 sampled every `every` of strain up to gamma_max.
std::vector<double> curve(double rate, double gamma_max, double every, std::uint64_t seed = 7) {
    auto sim = demlab::test::small_assembly(400, seed);
    demlab::test::shear_at_constant_sigma22(sim, rate);
    const double a0 = sim.cell().shear();
    std::vector<double> out;
    for (double next = every; next <= gamma_max + 1e-12; next += every) {
        while (shear_strain(sim, a0) < next) sim.step();
        out.push_back(sim.contact_stress().s21);
    }
    return out;
}
}  // namespace

TEST(Servo, HoldsSigma22WithinHalfAPercentDuringShear) {
    auto sim = demlab::test::small_assembly();
    demlab::test::shear_at_constant_sigma22(sim, 1e-4);
    const double a0 = sim.cell().shear();
    double worst = 0.0, l2_start = sim.cell().l2();
    while (shear_strain(sim, a0) < 0.01) {
        sim.run(100);
        worst = std::max(worst, std::abs(sim.contact_stress().s22 + 1.0));
    }
    EXPECT_LT(worst, 0.005);
    EXPECT_NE(sim.cell().l2(), l2_start);       // the servo did work (dilation)
    EXPECT_GT(sim.contact_stress().s21, 0.05);  // and the packing carries shear
}

TEST(Coulomb, NoContactExceedsTheFrictionLimitAndSomeSlide) {
    auto sim = demlab::test::small_assembly();
    demlab::test::shear_at_constant_sigma22(sim, 1e-3);
    std::int64_t sliding = 0;
    for (int k = 0; k < 20; ++k) {
        sim.run(500);
        for (const auto& c : sim.contact_forces())
            ASSERT_LE(std::abs(c.ft), sim.contact_law().friction * c.fn * (1 + 1e-12) + 1e-15);
        sliding += sim.contact_stats().sliding;
    }
    EXPECT_GT(sliding, 0);
}

TEST(Seam, ParticlesWrapCorrectlyToFiftyPercentStrain) {
    auto sim = demlab::test::small_assembly();
    demlab::test::shear_at_constant_sigma22(sim, 1e-2);
    const double a0 = sim.cell().shear();
    while (shear_strain(sim, a0) < 0.5) sim.run(100);
    EXPECT_GE(std::abs(sim.cell().wraps()), 1);  // the lattice basis was reduced at least once
    const ContactStats st = sim.contact_stats();
    EXPECT_LT(st.max_overlap, 0.02);  // no interpenetration at the seam
    EXPECT_GT(st.coordination, 2.0);  // still a connected packing (dilated: I = 1e-2)
    EXPECT_NEAR(sim.contact_stress().s22, -1.0, 0.05);
    // Unwrapped displacements follow the imposed mean gradient: slope of u1 on the reference x2.
    double sy = 0, su = 0, syy = 0, syu = 0;
    const double n = static_cast<double>(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        const double y = sim.unwrapped_position(i).y - sim.displacement(i).y;
        const double u = sim.displacement(i).x;
        sy += y;
        su += u;
        syy += y * y;
        syu += y * u;
    }
    const double slope = (syu - sy * su / n) / (syy - sy * sy / n);
    EXPECT_NEAR(slope, 0.5, 0.1);
}

// Mean sigma21 curve over a few seeded packings: a 400-disk packing has single slip events
// before its peak already, which move one curve by more than the rate does; the rate's effect is
// judged on the mean, as the issue asks past the peak.
std::vector<double> mean_curve(double rate, double gamma_max, double every) {
    std::vector<double> mean;
    const std::uint64_t seeds[] = {7, 8, 9};
    for (auto seed : seeds) {
        const auto c = curve(rate, gamma_max, every, seed);
        if (mean.empty()) mean.assign(c.size(), 0.0);
        for (std::size_t k = 0; k < c.size(); ++k) mean[k] += c[k] / std::size(seeds);
    }
    return mean;
}

TEST(RateConvergence, HalvingTheStrainRateChangesSigma21ByUnderOnePercentOfPeakUpToPeak) {
    const double gamma_max = 0.02, every = 5e-4;
    const auto fast = mean_curve(1e-4, gamma_max, every);
    const auto slow = mean_curve(5e-5, gamma_max, every);
    std::size_t peak = 0;
    for (std::size_t k = 0; k < slow.size(); ++k)
        if (slow[k] > slow[peak]) peak = k;
    const double peak_value = slow[peak];
    ASSERT_GT(peak_value, 0.1);
    for (std::size_t k = 0; k <= peak; ++k)
        EXPECT_LT(std::abs(fast[k] - slow[k]), 0.01 * peak_value)
            << "gamma " << (k + 1) * every << ": " << fast[k] << " vs " << slow[k];
}
