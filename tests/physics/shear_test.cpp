// Quasi-static shear of a small dense packing at constant sigma22: servo accuracy, the Coulomb
// limit, seam crossings to large strain, and convergence with the strain rate.
#include <gtest/gtest.h>

#include <algorithm>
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

// sigma21/p0 curves of a few seeded packings: a 400-disk packing has single slip events before
// its peak already, which move one curve by more than the rate does; the rate's effect is judged
// on the mean, as the issue asks past the peak.
std::vector<std::vector<double>> seed_curves(double rate, double gamma_max, double every) {
    std::vector<std::vector<double>> out;
    for (std::uint64_t seed : {7, 8, 9}) out.push_back(curve(rate, gamma_max, every, seed));
    return out;
}

std::vector<double> mean_of(const std::vector<std::vector<double>>& curves) {
    std::vector<double> mean(curves[0].size(), 0.0);
    for (const auto& c : curves)
        for (std::size_t k = 0; k < c.size(); ++k) mean[k] += c[k] / curves.size();
    return mean;
}

/// Mean of v[from..].
double average(const std::vector<double>& v, std::size_t from = 0) {
    double s = 0.0;
    for (std::size_t k = from; k < v.size(); ++k) s += v[k];
    return s / static_cast<double>(v.size() - from);
}

TEST(RateConvergence, HalvingTheStrainRateChangesSigma21ByUnderOnePercentOfPeakUpToPeak) {
    const double gamma_max = 0.02, every = 5e-4;
    const auto fast_seeds = seed_curves(1e-4, gamma_max, every);
    const auto slow_seeds = seed_curves(5e-5, gamma_max, every);
    const auto fast = mean_of(fast_seeds), slow = mean_of(slow_seeds);
    const double peak_value = *std::max_element(slow.begin(), slow.end());
    ASSERT_GT(peak_value, 0.1);
    // At 400 disks the curve hardens to about 1 % strain and then wanders on a plateau of slip
    // events, whose maximum can fall anywhere on it: "up to the peak" is the hardening branch, up
    // to where the mean curve first reaches 95 % of its maximum.
    std::size_t peak = 0;
    while (slow[peak] < 0.95 * peak_value) ++peak;
    for (std::size_t k = 0; k <= peak; ++k)
        EXPECT_LT(std::abs(fast[k] - slow[k]), 0.01 * peak_value)
            << "gamma " << (k + 1) * every << ": " << fast[k] << " vs " << slow[k];
    // Past it, statistically over the seeds: the plateau's mean level moves by less than 1 % of
    // the peak, or by less than three standard errors of the seeds' paired differences.
    std::vector<double> diff;
    for (std::size_t s = 0; s < fast_seeds.size(); ++s)
        diff.push_back(average(fast_seeds[s], peak + 1) - average(slow_seeds[s], peak + 1));
    const double d = average(diff);
    double var = 0.0;
    for (double x : diff) var += (x - d) * (x - d) / static_cast<double>(diff.size() - 1);
    const double standard_error = std::sqrt(var / static_cast<double>(diff.size()));
    EXPECT_LT(std::abs(d), std::max(0.01 * peak_value, 3.0 * standard_error))
        << "plateau past gamma " << (peak + 1) * every << ": fast - slow = " << d
        << ", standard error " << standard_error;
}
