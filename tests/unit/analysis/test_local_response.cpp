// Pearson's correlation with its Fisher interval, and the rotation and spin measures of §5.5,
// against cases worked by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "analysis/correlation.hpp"
#include "analysis/moduli_fit.hpp"
#include "analysis/rotations.hpp"

using namespace demlab::analysis;

TEST(Pearson, ExactLinesGiveOneAndMinusOne) {
    const std::vector<double> x{1, 2, 3, 4, 5}, up{3, 5, 7, 9, 11}, down{10, 8, 6, 4, 2};
    EXPECT_NEAR(pearson(x, up).r, 1.0, 1e-15);
    EXPECT_NEAR(pearson(x, down).r, -1.0, 1e-15);
}

// r = Sxy / sqrt(Sxx Syy) on four points worked by hand: x = 0,1,2,3, y = 0,2,1,3 gives
// Sxx = Syy = 5, Sxy = 4, r = 0.8; z = atanh 0.8 = 1.0986, half-width 1.96 / 1 (n − 3 = 1).
TEST(Pearson, FourPointsAndTheirFisherInterval) {
    const Correlation c = pearson(std::vector<double>{0, 1, 2, 3}, std::vector<double>{0, 2, 1, 3});
    EXPECT_EQ(c.n, 4);
    EXPECT_NEAR(c.r, 0.8, 1e-15);
    EXPECT_NEAR(c.lo, std::tanh(std::atanh(0.8) - 1.959963984540054), 1e-12);
    EXPECT_NEAR(c.hi, std::tanh(std::atanh(0.8) + 1.959963984540054), 1e-12);
    EXPECT_LT(c.lo, 0.0);  // four points cannot tell 0.8 from zero
}

// Pairs drawn with a known correlation of 0.54: the interval covers it, and shrinks as 1/√n.
TEST(Pearson, RecoversAKnownCorrelationWithinItsInterval) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> z;
    const double rho = 0.54;
    std::vector<double> x, y;
    for (int i = 0; i < 4000; ++i) {
        const double a = z(rng), b = z(rng);
        x.push_back(a), y.push_back(rho * a + std::sqrt(1 - rho * rho) * b);
    }
    const Correlation c = pearson(x, y);
    EXPECT_LT(c.lo, rho);
    EXPECT_GT(c.hi, rho);
    EXPECT_LT(c.hi - c.lo, 0.06);
    EXPECT_NEAR(c.standard_error(), (1 - rho * rho) / std::sqrt(4000.0), 2e-3);
}

TEST(Pearson, RefusesWhatHasNoCorrelation) {
    const std::vector<double> x{1, 2, 3, 4}, flat{2, 2, 2, 2};
    EXPECT_THROW(pearson(x, flat), FitError);
    EXPECT_THROW(pearson(flat, x), FitError);
    EXPECT_THROW(pearson(std::vector<double>{1, 2, 3}, std::vector<double>{1, 2, 4}), FitError);
    EXPECT_THROW(pearson(x, std::vector<double>{1, 2, NAN, 4}), FitError);
    EXPECT_THROW(pearson(x, std::vector<double>{1, 2, 3}), FitError);
}

// Counter-clockwise positive: a positive shear turns the material clockwise by γ/2.
TEST(RotationRatio, IsOneWhenTheParticlesTurnWithTheContinuum) {
    const std::vector<double> gamma{0.02, -0.01, 0.0, 0.04};
    std::vector<double> theta;
    for (double g : gamma) theta.push_back(-0.5 * g);
    EXPECT_NEAR(rotation_ratio(gamma, theta), 1.0, 1e-15);
    for (double& t : theta) t *= -3.0;
    EXPECT_NEAR(rotation_ratio(gamma, theta), -3.0, 1e-15);
}

// Least squares through the origin weighs the strained slices: Σ θ f / Σ f², f = −γ/2.
TEST(RotationRatio, WeighsTheSlicesByTheirStrain) {
    const std::vector<double> gamma{0.02, 0.04}, theta{-0.02, -0.01};  // ratios 2 and 0.5
    // f = −0.01, −0.02: (0.0002 + 0.0002) / (0.0001 + 0.0004) = 0.8
    EXPECT_NEAR(rotation_ratio(gamma, theta), 0.8, 1e-14);
    EXPECT_THROW(rotation_ratio(std::vector<double>{0.0, 0.0}, theta), FitError);
    EXPECT_THROW(rotation_ratio(gamma, std::vector<double>{0.1}), FitError);
}

// Increments ±0.012 about a mean of −0.0005 over Δγ = 0.002: sd 0.012·√(4/3), field 0.001;
// median −0.0005, every absolute deviation 0.012: robust spread 1.4826 × 12.
TEST(SpinSpread, IsTheIncrementSpreadOverHalfTheShearIncrement) {
    const std::vector<double> inc{0.0115, -0.0125, 0.0115, -0.0125};
    const SpinSpread s = spin_spread(inc, 0.002);
    EXPECT_NEAR(s.sd_ratio, 12.0 * std::sqrt(4.0 / 3.0), 1e-12);
    EXPECT_NEAR(s.robust_ratio, 1.482602218505602 * 12.0, 1e-9);
    EXPECT_NEAR(spin_spread(inc, -0.002).sd_ratio, s.sd_ratio, 1e-15);
    EXPECT_THROW(spin_spread(inc, 0.0), FitError);
    EXPECT_THROW(spin_spread(std::vector<double>{0.01}, 0.002), FitError);
    EXPECT_THROW(spin_spread(std::vector<double>{0.01, NAN}, 0.002), FitError);
}

// One rattler spinning a full radian among 99 particles with normal spins of spread 0.012: the
// standard deviation grows ~8-fold, the robust spread stays near 12.
TEST(SpinSpread, TheRobustSpreadDiscountsAFreelySpinningRattler) {
    std::mt19937_64 rng(3);
    std::normal_distribution<double> z(0.0, 0.012);
    std::vector<double> inc;
    for (int i = 0; i < 99; ++i) inc.push_back(z(rng));
    const SpinSpread core = spin_spread(inc, 0.002);
    inc.push_back(1.0);
    const SpinSpread with = spin_spread(inc, 0.002);
    EXPECT_GT(with.sd_ratio, 6.0 * core.sd_ratio);
    EXPECT_NEAR(with.robust_ratio, 12.0, 2.5);
    EXPECT_NEAR(with.robust_ratio, core.robust_ratio, 0.05 * core.robust_ratio);
}
