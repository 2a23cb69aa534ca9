#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {
namespace {

// Portable standard normal deviates (Box-Muller over mt19937_64, whose output the standard fixes).
class Normal {
  public:
    explicit Normal(std::uint64_t seed) : rng_(seed) {}
    double operator()() {
        const double u1 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
        const double u2 = (static_cast<double>(rng_() >> 11) + 0.5) * 0x1.0p-53;
        return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * std::numbers::pi * u2);
    }

  private:
    std::mt19937_64 rng_;
};

TEST(LineFit, RecoversExactLine) {
    const std::vector<double> x{-0.3, -0.1, 0.0, 0.2, 0.7};
    std::vector<double> y;
    for (double v : x) y.push_back(183.0 + 65.0 * v);
    const LineFit f = fit_line(x, y);
    EXPECT_NEAR(f.a, 183.0, 1e-11);
    EXPECT_NEAR(f.b, 65.0, 1e-11);
    EXPECT_NEAR(f.se_a, 0.0, 1e-10);
    EXPECT_NEAR(f.se_b, 0.0, 1e-10);
    EXPECT_NEAR(f.r_squared, 1.0, 1e-14);
    EXPECT_EQ(f.dof, 3);
    EXPECT_NEAR(f.t_critical, 3.182446305, 1e-8);  // t_{0.975, 3}
}

TEST(LineFit, StandardErrorsMatchTextbookFormulas) {
    // Hand-checkable data: x = 1..5, y = {2, 4, 5, 4, 5}: b = 0.6, a = 2.2, SSE = 2.4.
    const std::vector<double> x{1, 2, 3, 4, 5};
    const std::vector<double> y{2, 4, 5, 4, 5};
    const LineFit f = fit_line(x, y, 0.90);
    EXPECT_NEAR(f.b, 0.6, 1e-14);
    EXPECT_NEAR(f.a, 2.2, 1e-14);
    const double s2 = 2.4 / 3.0;
    EXPECT_NEAR(f.se_b, std::sqrt(s2 / 10.0), 1e-14);
    EXPECT_NEAR(f.se_a, std::sqrt(s2 * (0.2 + 9.0 / 10.0)), 1e-14);
    EXPECT_NEAR(f.cov_ab, -3.0 * s2 / 10.0, 1e-14);
    EXPECT_NEAR(f.t_critical, 2.353363435, 1e-8);  // t_{0.95, 3}
    EXPECT_NEAR(f.ci_b.hi - f.ci_b.lo, 2.0 * f.t_critical * f.se_b, 1e-14);
}

TEST(LineFit, DegenerateInputsThrowNamingTheQuantity) {
    const std::vector<double> two{0.0, 1.0};
    try {
        (void)fit_line(two, two);
        FAIL() << "expected FitError";
    } catch (const FitError& e) {
        EXPECT_NE(std::string(e.what()).find("at least 3 points"), std::string::npos) << e.what();
    }
    const std::vector<double> same{0.5, 0.5, 0.5, 0.5};
    const std::vector<double> y{1.0, 2.0, 3.0, 4.0};
    try {
        (void)fit_line(same, y);
        FAIL() << "expected FitError";
    } catch (const FitError& e) {
        EXPECT_NE(std::string(e.what()).find("x has zero variance"), std::string::npos) << e.what();
    }
    const std::vector<double> three{0.0, 1.0, 2.0};
    EXPECT_THROW((void)fit_line(three, y), FitError);  // lengths differ
    EXPECT_THROW((void)fit_line(three, std::vector<double>{1, NAN, 2}), FitError);  // not finite
}

// Synthetic G' data like paper Fig. G_gammap_pp: nine shapes n = 0..8, x = γ''/γ in [-0.16, 0],
// G' = G0 + B2 x + noise. Over many replicates the 95 % intervals must cover the truth at 95 %
// (binomial sd 0.49 % for 2000 trials), and the reported standard errors must match the spread.
TEST(LineFit, ConfidenceIntervalsCoverAtTheNominalRate) {
    const double G0 = 183.0;
    const double B2 = 65.0;
    const double noise = 2.5;
    std::vector<double> x;
    for (int k = 0; k <= 8; ++k) x.push_back(-0.02 * k);
    Normal normal(20260315);
    const int trials = 2000;
    int cover_a = 0, cover_b = 0;
    double sum_b = 0.0, sum_b2 = 0.0, sum_se_b = 0.0;
    std::vector<double> y(x.size());
    for (int t = 0; t < trials; ++t) {
        for (std::size_t i = 0; i < x.size(); ++i) y[i] = G0 + B2 * x[i] + noise * normal();
        const SmallStrainModuli m = fit_small_strain_moduli(x, y);
        cover_a += m.fit.ci_a.contains(G0) ? 1 : 0;
        cover_b += m.fit.ci_b.contains(B2) ? 1 : 0;
        sum_b += m.B2();
        sum_b2 += m.B2() * m.B2();
        sum_se_b += m.fit.se_b;
    }
    const double rate_a = static_cast<double>(cover_a) / trials;
    const double rate_b = static_cast<double>(cover_b) / trials;
    std::printf("  coverage of the 95 %% CI over %d replicates: a %.4f, b %.4f\n", trials, rate_a,
                rate_b);
    EXPECT_NEAR(rate_a, 0.95, 0.02);
    EXPECT_NEAR(rate_b, 0.95, 0.02);
    const double mean_b = sum_b / trials;
    const double sd_b = std::sqrt(sum_b2 / trials - mean_b * mean_b);
    EXPECT_NEAR(mean_b, B2, 4.0 * sd_b / std::sqrt(trials));  // unbiased
    // E[se_b] is slightly below sd_b (E[s] < sigma): c4(7) = 0.9638.
    EXPECT_NEAR(sum_se_b / trials / sd_b, 0.9638, 0.04);
    // Theoretical sd of the slope: sigma / sqrt(Sxx).
    double mx = 0.0, sxx = 0.0;
    for (double v : x) mx += v / x.size();
    for (double v : x) sxx += (v - mx) * (v - mx);
    EXPECT_NEAR(sd_b, noise / std::sqrt(sxx), 0.05 * noise / std::sqrt(sxx));
}

TEST(MicrobandSpacing, PaperModuliGiveThePaperRange) {
    // §6.1: G0 ≈ 183 p0, B2 between 50 and 80 D50² p0 -> λ between 3.3 and 4.2 D50.
    const MicrobandSpacing lo = microband_spacing(183.0, 50.0);
    const MicrobandSpacing hi = microband_spacing(183.0, 80.0);
    EXPECT_NEAR(lo.lambda, 2.0 * std::numbers::pi * std::sqrt(50.0 / 183.0), 1e-12);
    EXPECT_NEAR(std::round(lo.lambda * 10.0) / 10.0, 3.3, 1e-12) << lo.lambda;
    EXPECT_NEAR(std::round(hi.lambda * 10.0) / 10.0, 4.2, 1e-12) << hi.lambda;
    EXPECT_EQ(lo.se_lambda, 0.0);
}

TEST(MicrobandSpacing, UncertaintyMatchesFiniteDifferencePropagation) {
    const double G0 = 183.0, B2 = 65.0, sG = 4.0, sB = 9.0, cov = -12.0;
    const MicrobandSpacing m = microband_spacing(G0, B2, sG, sB, cov, 2.0);
    auto lam = [](double g, double b) { return 2.0 * std::numbers::pi * std::sqrt(b / g); };
    const double d = 1e-5;
    const double dG = (lam(G0 + d, B2) - lam(G0 - d, B2)) / (2 * d);
    const double dB = (lam(G0, B2 + d) - lam(G0, B2 - d)) / (2 * d);
    const double var = dG * dG * sG * sG + dB * dB * sB * sB + 2 * dG * dB * cov;
    EXPECT_NEAR(m.se_lambda, std::sqrt(var), 1e-8);
    EXPECT_NEAR(m.ci.hi - m.lambda, 2.0 * m.se_lambda, 1e-12);
}

TEST(MicrobandSpacing, NonPositiveRatioThrowsNamingB2OverG0) {
    for (auto [g, b] : {std::pair{183.0, -50.0}, std::pair{183.0, 0.0}, std::pair{-183.0, 50.0},
                        std::pair{0.0, 50.0}}) {
        try {
            (void)microband_spacing(g, b);
            FAIL() << "expected FitError for G0 = " << g << ", B2 = " << b;
        } catch (const FitError& e) {
            EXPECT_NE(std::string(e.what()).find("B2/G0"), std::string::npos) << e.what();
        }
    }
}

TEST(MicrobandSpacing, FromAFitCarriesItsCovariance) {
    std::vector<double> x{0.0, -0.02, -0.04, -0.06, -0.08, -0.10, -0.12, -0.14, -0.16};
    std::vector<double> y;
    Normal normal(7);
    for (double v : x) y.push_back(183.0 + 65.0 * v + 1.5 * normal());
    const SmallStrainModuli m = fit_small_strain_moduli(x, y);
    const MicrobandSpacing s = microband_spacing(m);
    const MicrobandSpacing direct =
        microband_spacing(m.G0(), m.B2(), m.fit.se_a, m.fit.se_b, m.fit.cov_ab, m.fit.t_critical);
    EXPECT_DOUBLE_EQ(s.lambda, direct.lambda);
    EXPECT_DOUBLE_EQ(s.se_lambda, direct.se_lambda);
    EXPECT_GT(s.se_lambda, 0.0);
    EXPECT_NEAR(s.ci.hi - s.lambda, m.fit.t_critical * s.se_lambda, 1e-12);
    EXPECT_NEAR(s.lambda - s.ci.lo, m.fit.t_critical * s.se_lambda, 1e-12);
}

}  // namespace
}  // namespace demlab::analysis
