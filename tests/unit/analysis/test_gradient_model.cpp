#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <string>
#include <vector>

#include "analysis/gradient_model.hpp"

namespace demlab::analysis {
namespace {

bool all_finite(const GradientSolution& s) {
    for (const auto* v : {&s.x2, &s.du1, &s.dgamma, &s.dgamma_p, &s.dgamma_pp}) {
        for (double d : *v) {
            if (!std::isfinite(d)) return false;
        }
    }
    return std::isfinite(s.dsigma21) && std::isfinite(s.residual_norm) && std::isfinite(s.rcond);
}

bool contains(const std::string& text, const std::string& part) {
    return text.find(part) != std::string::npos;
}

// The right-hand side of the paper's incremental law, written out independently of the solver:
// G^ep dγ (loading: ∫ G^ep,+ from γo; unloading: G^ep,- dγ) + B1(θ)|dγ'| + B2^ep,± dγ''.
double model_stress(const GradientModelParams& p, double x, double g, double gp, double gpp) {
    double t_g = p.G_minus * g;
    if (g > 0.0) {
        const bool weak = p.has_weak_zone && x >= p.weak_zone.x_begin && x <= p.weak_zone.x_end;
        t_g = weak ? p.weak_zone.G_plus * g : p.G_plus.integral(p.gamma_o, p.gamma_o + g);
    }
    const double q = std::fabs(gp);
    const double b1 = (q == 0.0 && g == 0.0) ? 0.0 : p.B1.value(std::atan2(q, g)) * q;
    const double t_b2 = gpp > 0.0 ? p.B2_plus * gpp : p.B2_minus * gpp;
    return t_g + b1 + t_b2;
}

// Same with an accumulated strain γo given at the point (no weak zone).
double model_stress_profile(const GradientModelParams& p, double go, double g, double gp,
                            double gpp) {
    GradientModelParams local = p;
    local.gamma_o = go;
    local.has_weak_zone = false;
    return model_stress(local, 0.0, g, gp, gpp);
}

// Table 2 moduli with a uniformly positive loading modulus (no weak zone).
GradientModelParams hardening_params() {
    GradientModelParams p = band_initiation_params();
    p.has_weak_zone = false;
    return p;
}

TEST(GradientModel, PiecewiseLinearValueSlopeIntegral) {
    const PiecewiseLinear f{{0.0, 1.0, 3.0}, {2.0, 4.0, 0.0}};
    EXPECT_DOUBLE_EQ(f.value(-1.0), 2.0);
    EXPECT_DOUBLE_EQ(f.value(0.5), 3.0);
    EXPECT_DOUBLE_EQ(f.value(2.0), 2.0);
    EXPECT_DOUBLE_EQ(f.value(5.0), 0.0);
    EXPECT_DOUBLE_EQ(f.slope(0.5), 2.0);
    EXPECT_DOUBLE_EQ(f.slope(2.0), -2.0);
    EXPECT_DOUBLE_EQ(f.slope(4.0), 0.0);
    // ∫_{-1}^{4} = 2 (flat) + 3 + 4 + 0 (flat).
    EXPECT_NEAR(f.integral(-1.0, 4.0), 9.0, 1e-14);
    EXPECT_NEAR(f.integral(2.0, 0.5), -(0.5 * (3.0 + 4.0) * 0.5 + 0.5 * (4.0 + 2.0)), 1e-14);
}

// With a uniformly positive loading modulus the paper found no band; our solver, seeded with
// band-like and rough perturbations, must return du1 = (x2/L) du1(L) with dσ21 = G^ep,+ dγ̄.
TEST(GradientModel, TrivialSolutionWhenItIsTheOnlyOne) {
    const GradientModelParams p = hardening_params();
    SolverOptions o;
    std::vector<std::vector<double>> seeds{
        {}, band_seed(p, o.intervals, 5.0, 4.0), band_seed(p, o.intervals, 30.0, 10.0)};
    std::vector<double> rough(static_cast<std::size_t>(o.intervals) + 1);
    for (std::size_t i = 0; i < rough.size(); ++i) {
        rough[i] = p.dgamma_bar * (1.0 + 0.8 * std::sin(0.37 * static_cast<double>(i * i)));
    }
    seeds.push_back(rough);
    for (const auto& seed : seeds) {
        o.initial_dgamma = seed;
        const GradientSolution s = solve_gradient_model(p, o);
        ASSERT_TRUE(s.converged) << s.diagnostic;
        EXPECT_GT(s.exact_iterations + (seed.empty() ? 1 : 0), 0) << s.diagnostic;
        const double ubar = p.dgamma_bar * p.L;
        for (std::size_t i = 0; i < s.x2.size(); ++i) {
            EXPECT_NEAR(s.du1[i], s.x2[i] / p.L * ubar, 1e-9 * ubar) << "x2 = " << s.x2[i];
            EXPECT_NEAR(s.dgamma[i], p.dgamma_bar, 1e-9 * p.dgamma_bar);
            EXPECT_EQ(s.loading[i], 1);
        }
        EXPECT_NEAR(s.dsigma21, 3.0 * p.dgamma_bar, 1e-9 * p.dgamma_bar);
        EXPECT_NEAR(s.peak_to_mean(), 1.0, 1e-8);
    }
}

// Manufactured solution: dγ*(x) = dγ̄ (0.2 + cos(πx/L)) loads the lower part and unloads the
// upper part, has dγ'' of both signs and |dγ'| > 0 inside, with dγ*'(0) = dγ*'(L) = 0. The source
// s(x) = G dγ* + B1|dγ*'| + B2 dγ*'' - dσ* makes it exact; the scheme is second order.
struct Manufactured {
    GradientModelParams p;
    double dsigma = 0.0;
    [[nodiscard]] double g(double x) const {
        return p.dgamma_bar * (0.2 + std::cos(std::numbers::pi * x / p.L));
    }
    [[nodiscard]] double gp(double x) const {
        const double k = std::numbers::pi / p.L;
        return -p.dgamma_bar * k * std::sin(k * x);
    }
    [[nodiscard]] double gpp(double x) const {
        const double k = std::numbers::pi / p.L;
        return -p.dgamma_bar * k * k * std::cos(k * x);
    }
    [[nodiscard]] double u(double x) const {
        const double k = std::numbers::pi / p.L;
        return p.dgamma_bar * (0.2 * x + std::sin(k * x) / k);
    }
    [[nodiscard]] double stress(double x) const {  // the model's right-hand side at dγ*
        return model_stress(p, x, g(x), gp(x), gpp(x));
    }
};

TEST(GradientModel, ManufacturedSolutionConvergesAtSecondOrder) {
    Manufactured m;
    m.p.L = 67.0;
    m.p.gamma_o = 0.01;
    m.p.dgamma_bar = 0.004;  // ∫0^L dγ* = 0.2 dγ̄ L: the constraint value below
    m.p.G_plus = {{0.0, 0.02}, {12.0, 4.0}};
    m.p.G_minus = 40.0;
    m.p.B2_plus = -100.0;
    m.p.B2_minus = -16.0;
    m.p.B1 = paper_B1_coupled();
    m.dsigma = 0.01;
    GradientModelParams solved = m.p;
    solved.dgamma_bar = 0.2 * m.p.dgamma_bar;
    SolverOptions o;
    o.source = [&m](double x) { return m.stress(x) - m.dsigma; };

    std::vector<double> err_g, err_u, err_s, hs;
    for (int n : {40, 80, 160, 320}) {
        o.intervals = n;
        const GradientSolution s = solve_gradient_model(solved, o);
        ASSERT_TRUE(s.converged) << s.diagnostic;
        double eg = 0.0, eu = 0.0;
        for (std::size_t i = 0; i < s.x2.size(); ++i) {
            eg = std::max(eg, std::fabs(s.dgamma[i] - m.g(s.x2[i])));
            eu = std::max(eu, std::fabs(s.du1[i] - m.u(s.x2[i])));
        }
        err_g.push_back(eg);
        err_u.push_back(eu);
        err_s.push_back(std::fabs(s.dsigma21 - m.dsigma));
        hs.push_back(m.p.L / n);
    }
    for (std::size_t k = 1; k < hs.size(); ++k) {
        const double order_g = std::log(err_g[k - 1] / err_g[k]) / std::log(hs[k - 1] / hs[k]);
        const double order_u = std::log(err_u[k - 1] / err_u[k]) / std::log(hs[k - 1] / hs[k]);
        const double order_s = std::log(err_s[k - 1] / err_s[k]) / std::log(hs[k - 1] / hs[k]);
        std::printf(
            "  h %.4f -> %.4f: |e_dgamma| %.3e order %.3f, |e_du1| %.3e order %.3f, "
            "|e_dsigma| %.3e order %.3f\n",
            hs[k - 1], hs[k], err_g[k], order_g, err_u[k], order_u, err_s[k], order_s);
        EXPECT_NEAR(order_g, 2.0, 0.3);
        EXPECT_NEAR(order_u, 2.0, 0.3);
    }
    EXPECT_LT(err_g.back(), 1e-3 * m.p.dgamma_bar);
}

// Fig. profiles_vs_theory(a): G^ep,+ = 3 p0 outside a thin weak zone of G^ep,+ = -1 p0. The
// solution localises in the weak zone (loading, softening) while the rest unloads.
TEST(GradientModel, WeakZoneGivesABandLikeSolution) {
    const GradientModelParams p = band_initiation_params(3.0);
    SolverOptions o;
    double first_ratio = 0.0;
    for (const auto& seed : {std::vector<double>{}, band_seed(p, o.intervals, 10.0, 5.0)}) {
        o.initial_dgamma = seed;
        const GradientSolution s = solve_gradient_model(p, o);
        ASSERT_TRUE(s.converged) << s.diagnostic;
        ASSERT_TRUE(all_finite(s));
        const double ratio = s.peak_to_mean();
        std::printf("  band: peak/mean dgamma %.3f, dsigma21 %.4e p0, %s\n", ratio, s.dsigma21,
                    s.diagnostic.c_str());
        EXPECT_GT(ratio, 5.0);
        const auto peak = std::max_element(s.dgamma.begin(), s.dgamma.end()) - s.dgamma.begin();
        EXPECT_LE(s.x2[static_cast<std::size_t>(peak)], p.weak_zone.x_end);
        EXPECT_EQ(s.loading.front(), 1);  // the band loads
        EXPECT_EQ(s.loading.back(), -1);  // the far field unloads
        EXPECT_LT(s.dsigma21, 0.0);       // with a stress drop
        // Half of the displacement is taken up within a quarter of the height.
        const std::size_t quarter = s.x2.size() / 4;
        EXPECT_GT(s.du1[quarter], 0.5 * s.du1.back());
        EXPECT_NEAR(s.du1.back(), p.dgamma_bar * p.L, 1e-12);
        // The returned profile satisfies the incremental law with one uniform dσ21 at every node.
        for (std::size_t i = 0; i < s.x2.size(); ++i) {
            const double rhs = model_stress(p, s.x2[i], s.dgamma[i], s.dgamma_p[i], s.dgamma_pp[i]);
            EXPECT_NEAR(rhs, s.dsigma21, 1e-9 * p.G_minus * p.dgamma_bar) << "x2 = " << s.x2[i];
        }
        if (first_ratio == 0.0) first_ratio = ratio;
        EXPECT_NEAR(ratio, first_ratio, 1e-6 * first_ratio);  // same solution from both seeds
    }
    // Mesh independence of the band: half the resolution changes the ratio by < 2 %.
    o.initial_dgamma.clear();
    o.intervals = 134;
    const GradientSolution coarse = solve_gradient_model(p, o);
    ASSERT_TRUE(coarse.converged) << coarse.diagnostic;
    EXPECT_NEAR(coarse.peak_to_mean(), first_ratio, 0.02 * first_ratio);
    // Without the weak zone the same moduli give the uniform solution (ratio 1).
    const GradientSolution uniform = solve_gradient_model(hardening_params(), SolverOptions{});
    ASSERT_TRUE(uniform.converged) << uniform.diagnostic;
    EXPECT_NEAR(uniform.peak_to_mean(), 1.0, 1e-8);
}

// Fig. profiles_vs_theory(b): the increment 2.0 % -> 2.5 % across an earlier band (accumulated
// strain 4 % at its centre, mean 2 %). Both parameter sets localise; the centre softens
// (γ past 2.7 %), the flanks still harden, the far field unloads; Model 1 (Series IV B2) gives a
// thicker band than Model 2 (B2 inferred from band C), as the paper reports.
TEST(GradientModel, PersistentBandModel1IsThickerThanModel2) {
    double extent[2] = {0.0, 0.0};
    double fwhm[2] = {0.0, 0.0};
    int k = 0;
    for (const GradientModelParams& base : {model1_params(), model2_params()}) {
        const GradientModelParams p = with_prior_band(base, 0.02, 5.0);
        ASSERT_NEAR(p.gamma_o_profile.value(0.0), 0.02 + 0.02 * (1.0 - 0.0661), 1e-3);
        const GradientSolution s = solve_gradient_model(p, SolverOptions{});
        ASSERT_TRUE(s.converged) << p.name << ": " << s.diagnostic;
        EXPECT_GT(s.peak_to_mean(), 5.0) << p.name;
        EXPECT_LT(s.dsigma21, 0.0);
        EXPECT_EQ(s.loading.back(), -1);
        bool softening = false, hardening = false;
        for (std::size_t i = 0; i < s.x2.size(); ++i) {
            const double go = p.gamma_o_profile.value(s.x2[i]);
            const double rhs =
                model_stress_profile(p, go, s.dgamma[i], s.dgamma_p[i], s.dgamma_pp[i]);
            EXPECT_NEAR(rhs, s.dsigma21, 1e-9 * p.G_minus * p.dgamma_bar) << "x2 = " << s.x2[i];
            if (s.loading[i] == 1) {
                const double tangent = p.G_plus.value(go + s.dgamma[i]);
                softening = softening || tangent < 0.0;
                hardening = hardening || tangent > 0.0;
                extent[k] = s.x2[i];
            }
            if (s.dgamma[i] > 0.5 * s.dgamma.front()) fwhm[k] = 2.0 * s.x2[i];
        }
        EXPECT_TRUE(softening && hardening) << p.name;
        std::printf(
            "  %s: peak/mean %.3f, dsigma21 %.4e p0, loading zone to x2 = %.2f, "
            "FWHM %.2f D50\n",
            p.name.c_str(), s.peak_to_mean(), s.dsigma21, extent[k], fwhm[k]);
        ++k;
    }
    EXPECT_GT(fwhm[0], 1.2 * fwhm[1]);
    EXPECT_GT(extent[0], 1.2 * extent[1]);
}

// A linear model (no switches, B1 = 0) whose Jacobian is exactly singular: mode k of the
// Neumann difference operator has G - B2 (4/h²) sin²(kπh/2L) = 0.
GradientModelParams singular_params(double G, int k, int intervals) {
    GradientModelParams p;
    p.L = 67.0;
    p.dgamma_bar = 0.002;
    const double h = p.L / intervals;
    const double s = std::sin(k * std::numbers::pi * h / (2.0 * p.L));
    const double lam = 4.0 / (h * h) * s * s;
    const double B2 = G / lam;
    p.G_plus = PiecewiseLinear::constant(G);
    p.G_minus = G;
    p.B2_plus = p.B2_minus = B2;
    p.B1 = PiecewiseLinear::constant(0.0);
    return p;
}

TEST(GradientModel, IllConditionedCaseFailsWithDiagnostic) {
    SolverOptions o;
    o.intervals = 100;
    // G0 = 183 p0 with B2 at the discrete microband resonance of mode 20 (B2 ≈ 33 D50² p0).
    const GradientModelParams p = singular_params(183.0, 20, o.intervals);
    const GradientSolution s = solve_gradient_model(p, o);
    std::printf("  singular (B2 = %.3f): %s\n", p.B2_plus, s.diagnostic.c_str());
    EXPECT_FALSE(s.converged);
    EXPECT_TRUE(contains(s.diagnostic, "ill-conditioned") || contains(s.diagnostic, "singular"))
        << s.diagnostic;
    EXPECT_TRUE(contains(s.diagnostic, "Newton steps")) << s.diagnostic;
    EXPECT_TRUE(all_finite(s));
    // Started away from the (non-isolated) uniform root, the failure comes from a Newton step.
    SolverOptions seeded = o;
    seeded.initial_dgamma = band_seed(p, o.intervals, 3.0, 6.0);
    const GradientSolution t = solve_gradient_model(p, seeded);
    std::printf("  singular, seeded: %s\n", t.diagnostic.c_str());
    EXPECT_FALSE(t.converged);
    EXPECT_TRUE(contains(t.diagnostic, "ill-conditioned") || contains(t.diagnostic, "singular"))
        << t.diagnostic;
    EXPECT_TRUE(all_finite(t));
    // Zero moduli: the Jacobian has a zero block.
    GradientModelParams zero = p;
    zero.G_plus = PiecewiseLinear::constant(0.0);
    zero.G_minus = 0.0;
    zero.B2_plus = zero.B2_minus = 0.0;
    const GradientSolution z = solve_gradient_model(zero, o);
    std::printf("  zero moduli: %s\n", z.diagnostic.c_str());
    EXPECT_FALSE(z.converged);
    EXPECT_TRUE(contains(z.diagnostic, "ill-conditioned") || contains(z.diagnostic, "singular"))
        << z.diagnostic;
    EXPECT_TRUE(all_finite(z));
    // Slightly off resonance the same problem is regular and gives the uniform solution.
    GradientModelParams off = p;
    off.B2_plus = off.B2_minus = 0.9 * p.B2_plus;
    const GradientSolution r = solve_gradient_model(off, o);
    EXPECT_TRUE(r.converged) << r.diagnostic;
}

TEST(GradientModel, NegativeModulusBifurcationFailsWithDiagnostic) {
    SolverOptions o;
    o.intervals = 134;
    // Softening everywhere (G^ep,± = -1 p0) with B2^ep = -1/k² at mode 5: B2 ≈ -18 D50² p0,
    // close to Table 2's B2^ep,- — the uniform solution is at a bifurcation point.
    const GradientModelParams p = singular_params(-1.0, 5, o.intervals);
    ASSERT_LT(p.B2_plus, 0.0);
    const GradientSolution s = solve_gradient_model(p, o);
    std::printf("  negative modulus (B2 = %.3f): %s\n", p.B2_plus, s.diagnostic.c_str());
    EXPECT_FALSE(s.converged);
    EXPECT_TRUE(contains(s.diagnostic, "ill-conditioned") || contains(s.diagnostic, "singular"))
        << s.diagnostic;
    EXPECT_TRUE(all_finite(s));
    SolverOptions seeded = o;
    seeded.initial_dgamma = band_seed(p, o.intervals, 4.0, 8.0);
    const GradientSolution t = solve_gradient_model(p, seeded);
    std::printf("  negative modulus, seeded: %s\n", t.diagnostic.c_str());
    EXPECT_FALSE(t.converged);
    EXPECT_TRUE(contains(t.diagnostic, "ill-conditioned") || contains(t.diagnostic, "singular"))
        << t.diagnostic;
    EXPECT_TRUE(all_finite(t));
}

TEST(GradientModel, InvalidInputAndIterationLimitFailCleanly) {
    GradientModelParams p = band_initiation_params();
    p.G_minus = std::nan("");
    GradientSolution s = solve_gradient_model(p, SolverOptions{});
    EXPECT_FALSE(s.converged);
    EXPECT_TRUE(contains(s.diagnostic, "G_minus")) << s.diagnostic;
    EXPECT_TRUE(s.dgamma.empty());

    p = band_initiation_params();
    SolverOptions o;
    o.initial_dgamma = {1.0, 2.0};
    s = solve_gradient_model(p, o);
    EXPECT_FALSE(s.converged);
    EXPECT_TRUE(contains(s.diagnostic, "initial_dgamma")) << s.diagnostic;

    o = SolverOptions{};
    o.max_newton_per_stage = 1;
    o.max_exact_iterations = 1;
    o.eps_min = o.eps_start;  // a single smoothed stage
    s = solve_gradient_model(p, o);
    std::printf("  capped: %s\n", s.diagnostic.c_str());
    EXPECT_FALSE(s.converged);
    EXPECT_TRUE(contains(s.diagnostic, "iteration limit")) << s.diagnostic;
    EXPECT_TRUE(all_finite(s));
    EXPECT_GT(s.residual_norm, 0.0);
}

TEST(GradientModel, PresetsCarryThePaperModuli) {
    const GradientModelParams b = band_initiation_params(2.0);
    EXPECT_EQ(b.G_plus.value(0.02), 3.0);
    EXPECT_EQ(b.weak_zone.G_plus, -1.0);
    EXPECT_EQ(b.L, 67.0);
    const GradientModelParams m1 = model1_params();
    EXPECT_EQ(m1.B2_plus, -100.0);
    EXPECT_EQ(m1.B2_minus, -16.0);
    EXPECT_DOUBLE_EQ(m1.G_plus.value(0.016), 3.0);
    EXPECT_DOUBLE_EQ(m1.G_plus.value(0.05), -1.0);
    const GradientModelParams m2 = model2_params();
    EXPECT_EQ(m2.B2_plus, -30.0);
    EXPECT_EQ(m2.B2_minus, -6.0);
    // B1 at Table 2's three conditions.
    EXPECT_DOUBLE_EQ(m1.B1.value(0.5 * std::numbers::pi), -14.0);
    EXPECT_DOUBLE_EQ(m1.B1.value(std::atan2(0.4, 1.0)), -3.0);
    EXPECT_DOUBLE_EQ(m1.B1.value(std::atan2(0.4, -1.0)), -11.0);
    // The presets solve (uniform start).
    for (const auto& p : {b, m1, m2}) {
        const GradientSolution s = solve_gradient_model(p, SolverOptions{});
        EXPECT_TRUE(s.converged) << p.name << ": " << s.diagnostic;
    }
}

}  // namespace
}  // namespace demlab::analysis
