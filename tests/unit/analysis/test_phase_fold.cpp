// Folding and averaging of Series III samples: the §2.6 images of a state fold onto one point,
// and the averaged curves of a synthetic objective material recover its law within their errors.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "analysis/moduli_fit.hpp"
#include "analysis/phase_fold.hpp"

namespace demlab::analysis {
namespace {

// An objective, isotropic synthetic law: even in γ', odd under (γ, γ'') -> -(γ, γ''), so the
// |γ'| term carries the sign of γ.
double law(double g, double gp, double gpp) {
    return 180.0 * g / (1.0 + 300.0 * std::abs(g)) - 3.0 * std::abs(gp) * (g < 0 ? -1.0 : 1.0) +
           60.0 * gpp;
}

TEST(PhaseFold, TheImagesOfAStateFoldOntoOnePoint) {
    const PhasePoint p{0.012, -0.003, 0.0007, 0.31};
    const PhasePoint images[] = {p,
                                 {p.gamma, -p.gamma_p, p.gamma_pp, p.sigma21},
                                 {-p.gamma, p.gamma_p, -p.gamma_pp, -p.sigma21},
                                 {-p.gamma, -p.gamma_p, -p.gamma_pp, -p.sigma21}};
    for (const auto& q : images) {
        const PhasePoint f = fold(q);
        EXPECT_EQ(f.gamma, 0.012);
        EXPECT_EQ(f.gamma_p, 0.003);
        EXPECT_EQ(f.gamma_pp, 0.0007);
        EXPECT_EQ(f.sigma21, 0.31);
    }
}

TEST(PhaseFold, ASinusoidSliceKeepsItsRatiosAndFoldsByTheSignOfGamma) {
    // Series III at phase theta: gamma = -B k sin, gamma' = -B k^2 cos, gamma'' = B k^3 sin.
    const double k = 2.0 * std::numbers::pi * 4 / 128.0;
    for (double theta : {0.4, 2.0, 3.6, 5.5}) {
        std::vector<double> g, gp, gpp, s;
        for (int t = 0; t <= 20; ++t) {
            const double B = -0.01 * t;  // grows from zero: the first point has no ratio
            g.push_back(-B * k * std::sin(theta));
            gp.push_back(-B * k * k * std::cos(theta));
            gpp.push_back(B * k * k * k * std::sin(theta));
            s.push_back(law(g.back(), gp.back(), gpp.back()));
        }
        const FoldedCurve c = fold_curve(g, gp, gpp, s);
        EXPECT_NEAR(c.ratio_pp, -k * k, 1e-12) << theta;
        EXPECT_NEAR(c.ratio_p, std::abs(k / std::tan(theta)), 1e-9) << theta;
        for (std::size_t i = 1; i < c.gamma.size(); ++i) {
            EXPECT_GT(c.gamma[i], c.gamma[i - 1]);
            EXPECT_NEAR(c.sigma21[i],
                        law(c.gamma[i], c.ratio_p * c.gamma[i], c.ratio_pp * c.gamma[i]), 1e-12);
        }
    }
}

TEST(PhaseFold, AveragedCurvesRecoverTheLawWithinTheirStandardErrors) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> noise(0.0, 0.02);
    std::uniform_real_distribution<double> phase(0.0, 2.0 * std::numbers::pi);
    const double k = 2.0 * std::numbers::pi * 8 / 128.0;
    std::vector<FoldedCurve> curves;
    for (int sample = 0; sample < 400; ++sample) {
        const double theta = phase(rng);
        if (std::abs(std::sin(theta)) < 0.05) continue;  // gamma ~ 0 along the whole path
        std::vector<double> g, gp, gpp, s;
        for (int t = 0; t <= 40; ++t) {
            const double B = -0.05 * t / 40.0 / k;
            g.push_back(-B * k * std::sin(theta));
            gp.push_back(-B * k * k * std::cos(theta));
            gpp.push_back(B * k * k * k * std::sin(theta));
            s.push_back(law(g.back(), gp.back(), gpp.back()) + (t ? noise(rng) : 0.0));
        }
        curves.push_back(fold_curve(g, gp, gpp, s));
    }
    const std::vector<double> edges_pp{-1.0, 0.0}, edges_p{0.0, 0.2, 0.5, 1.0},
        grid{0.005, 0.01, 0.02, 0.03};
    const auto bins = average_curves(curves, edges_pp, edges_p, grid);
    ASSERT_EQ(bins.size(), 3u);
    int checked = 0;
    for (const auto& b : bins) {
        EXPECT_LE(b.samples, 128u);
        // The bin's members, as average_curves takes them: the first 128 in input order.
        std::vector<const FoldedCurve*> members;
        for (const auto& c : curves)
            if (c.ratio_p >= b.ratio_p_lo && c.ratio_p < b.ratio_p_hi && members.size() < b.samples)
                members.push_back(&c);
        for (std::size_t i = 0; i < b.gamma.size(); ++i) {
            if (b.count[i] < 10) continue;
            // The mean of the law over the members that reach this strain (not the law at the
            // bin's mean ratio: the law is not linear in the ratios across a bin).
            double expected = 0.0;
            std::size_t m = 0;
            for (const FoldedCurve* c : members) {
                if (c->gamma.back() < b.gamma[i]) continue;
                expected += law(b.gamma[i], c->ratio_p * b.gamma[i], c->ratio_pp * b.gamma[i]);
                ++m;
            }
            ASSERT_EQ(m, b.count[i]);
            expected /= static_cast<double>(m);
            EXPECT_NEAR(b.mean[i], expected, 4.0 * b.standard_error[i])
                << "bin " << b.ratio_p_lo << " gamma " << b.gamma[i];
            EXPECT_GT(b.standard_error[i], 0.0);
            ++checked;
        }
    }
    EXPECT_GT(checked, 6);
}

TEST(PhaseFold, BadInputIsRefusedWithTheArgumentNamed) {
    const std::vector<double> two{0.0, 0.01}, one{0.0};
    EXPECT_THROW(fold_curve(two, two, two, one), FitError);
    EXPECT_THROW(fold_curve(one, one, one, one), FitError);
    const std::vector<double> zero{0.0, 0.0};
    try {
        fold_curve(zero, zero, zero, zero);
        ADD_FAILURE() << "gamma = 0 along the path has no ratios";
    } catch (const FitError& e) {
        EXPECT_NE(std::string(e.what()).find("min_gamma"), std::string::npos);
    }
    const std::vector<double> flips{0.01, -0.01};
    EXPECT_THROW(fold_curve(flips, two, two, two), FitError);
    const std::vector<double> nan{0.0, std::nan("")};
    EXPECT_THROW(fold_curve(two, two, nan, two), FitError);
    const FoldedCurve c = fold_curve(two, two, two, two);
    const std::vector<double> bad_edges{0.0}, edges{-1.0, 1.0}, grid{0.01}, unsorted{0.02, 0.01};
    try {
        average_curves(std::span(&c, 1), bad_edges, edges, grid);
        ADD_FAILURE();
    } catch (const FitError& e) {
        EXPECT_NE(std::string(e.what()).find("edges_pp"), std::string::npos);
    }
    EXPECT_THROW(average_curves(std::span(&c, 1), edges, edges, unsorted), FitError);
    EXPECT_THROW(average_curves(std::span(&c, 1), edges, edges, grid, 0), FitError);
}

}  // namespace
}  // namespace demlab::analysis

namespace demlab::analysis {
// Outside its points the interpolation holds the end values (beyond the last it read past the
// end of y: a heap overflow under ASan when a Series II curve ended before the asked strain).
TEST(PhaseFold, InterpolationHoldsTheEndValues) {
    const std::vector<double> x{0.0, 1.0, 2.0}, y{10.0, 20.0, 40.0};
    EXPECT_DOUBLE_EQ(interpolate(x, y, -1.0), 10.0);
    EXPECT_DOUBLE_EQ(interpolate(x, y, 1.5), 30.0);
    EXPECT_DOUBLE_EQ(interpolate(x, y, 2.0), 40.0);
    EXPECT_DOUBLE_EQ(interpolate(x, y, 5.0), 40.0);
}
}  // namespace demlab::analysis
