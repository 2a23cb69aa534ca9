#pragma once
// The one-dimensional non-linear gradient model of shear bands (paper §6.2.2, Eqs.
// dgammapp_ep, equilibrium, boundary_all):
//
//     dσ21 = G^ep(dγ) dγ + B1^ep(dγ, |dγ'|) |dγ'| + B2^ep(dγ'') dγ''     on x2 in [0, L],
//
// with dσ21 uniform (equilibrium, no body force) and unknown, dγ = d(du1)/dx2, and
//
//     du1(0) = 0,  du1(L) = dγ̄ L,  dγ'(0) = 0,  dγ'(L) = 0.
//
// Units: lengths in D50, stresses and moduli in p0. The increment is taken after a monotonic
// loading to γo > 0, so "loading" means dγ > 0 (dγ/γo > 0) and B2^ep,+ applies where dγ'' > 0.
//
// The equation is solved for the strain increment dγ on a uniform node mesh x_i = i h
// (i = 0..N, h = L/N) with second-order central differences; du1 = ∫ dγ (trapezoid), so the two
// displacement conditions become du1(0) = 0 and the constraint ∫0^L dγ = dγ̄ L, and
// dγ'(0) = dγ'(L) = 0 are imposed with mirror ghost nodes. Unknowns: dγ_0..dγ_N and dσ21.
// Newton's method with Eigen's SparseLU; the non-smooth terms (|dγ'|, the loading/unloading
// switch of G^ep and of B2^ep) are smoothed, |x| ≈ sqrt(x² + ε²) - ε, with continuation ε → 0,
// then finished by a semismooth (active-set) Newton iteration on the exact, non-smooth equations.
// See docs/analysis.md.

#include <functional>
#include <string>
#include <vector>

namespace demlab::analysis {

/// A piecewise-linear function through (x[k], y[k]), x strictly increasing, constant beyond the
/// ends. One point means a constant.
struct PiecewiseLinear {
    std::vector<double> x;
    std::vector<double> y;
    [[nodiscard]] double value(double at) const;
    [[nodiscard]] double slope(double at) const;  ///< 0 beyond the ends
    /// ∫_{a}^{b} value(s) ds (exact for the piecewise-linear function).
    [[nodiscard]] double integral(double a, double b) const;
    static PiecewiseLinear constant(double v) { return {{0.0}, {v}}; }
};

/// A sub-interval [x_begin, x_end] of [0, L] where the loading modulus is replaced by G_plus.
struct WeakZone {
    double x_begin = 0.0;
    double x_end = 0.0;
    double G_plus = -1.0;  ///< p0
};

struct GradientModelParams {
    std::string name = "custom";
    double L = 67.0;       ///< half-height of the assembly (D50)
    double gamma_o = 0.0;  ///< accumulated strain before the increment (>= 0)
    /// Optional accumulated strain against x2 (a band formed earlier, as band C at 2 %): when it
    /// has points it replaces the uniform gamma_o; values must be >= 0.
    PiecewiseLinear gamma_o_profile{{}, {}};
    double dgamma_bar = 0.005;  ///< mean strain increment: du1(L) = dgamma_bar L
    /// Loading modulus G^ep,+ against the accumulated local strain γ = γo + dγ (p0). The loading
    /// part of the stress increment is ∫_{γo}^{γo+dγ} G^ep,+(s) ds (= G^ep,+ dγ when constant).
    PiecewiseLinear G_plus = PiecewiseLinear::constant(3.0);
    double G_minus = 100.0;   ///< unloading modulus G^ep,- (p0), dγ < 0
    double B2_plus = -100.0;  ///< B2^ep,+ (D50² p0), dγ'' > 0
    double B2_minus = -16.0;  ///< B2^ep,- (D50² p0), dγ'' < 0
    /// B1^ep (D50 p0) against θ = atan2(|dγ'| D50, dγ) in [0, π]: θ = π/2 is dγ = 0, θ < π/2
    /// loading, θ > π/2 unloading. One point = constant B1.
    PiecewiseLinear B1 = PiecewiseLinear::constant(0.0);
    bool has_weak_zone = false;
    WeakZone weak_zone;
};

/// B1^ep consistent with Table 2 and Fig. coupling_2: -14 at dγ = 0, -3 at |dγ'|/dγ = 0.4,
/// -11 at |dγ'|/dγ = -0.4, and 0 (the paper's speculation) as |dγ'|/dγ -> 0 on either side.
PiecewiseLinear paper_B1_coupled();

/// Fig. profiles_vs_theory(a), band B: G^ep,+ = 3 p0 with a weak zone G^ep,+ = -1 p0 on
/// [0, weak_half_width], Table 2 B2^ep,±, coupled B1. G^ep,- (read from a figure the text does not
/// tabulate) is an assumed 100 p0; the increment dγ̄ = 0.5 % is an assumption too.
GradientModelParams band_initiation_params(double weak_half_width = 3.0);
/// Fig. profiles_vs_theory(b), band C, Model 1: increment 2.0 % -> 2.5 %, G^ep,+ following the
/// softening curve (3 p0 at 1.6 %, 0 at 2.7 %, -1 p0 from 4 %; read from the text, the dashed
/// line itself is not tabulated), B2^ep,+ = -100, B2^ep,- = -16 D50² p0 (Table 2).
GradientModelParams model1_params();
/// As model1_params() with the band-inferred Model 2 values B2^ep,+ = -30, B2^ep,- = -6 D50² p0.
GradientModelParams model2_params();

/// A copy of `params` whose accumulated strain carries an earlier band at x2 = 0:
/// γo(x2) = γo + amplitude (exp(-(x2/width)²) - mean), so that its mean stays γo (sampled every
/// D50/4). With Model 1/2 this puts the band centre past the softening strain, as in band C.
/// Throws std::invalid_argument when γo(x2) would be negative or width <= 0.
GradientModelParams with_prior_band(GradientModelParams params, double amplitude, double width);

struct SolverOptions {
    int intervals = 268;             ///< N (h = L/N)
    double eps_start = 1.0;          ///< first smoothing width, relative to |dγ̄| (per D50^k)
    double eps_factor = 0.1;         ///< ε_{k+1} = factor ε_k
    double eps_min = 1e-6;           ///< last smoothed stage (relative), then the exact stage
    int max_newton_per_stage = 60;   ///< Newton iterations for each ε
    int max_exact_iterations = 200;  ///< semismooth/active-set iterations at ε = 0
    int continuation_retries = 2;    ///< restarts with factor^(1/2) after a soft failure
    int max_full_steps = 10;         ///< full steps allowed per stage when backtracking fails
    double tolerance = 1e-10;        ///< ‖F‖∞ ≤ tolerance · modulus_scale · |dγ̄|
    double rcond_min = 1e-12;        ///< smaller estimated reciprocal condition number: failure
    /// Initial dγ at the N+1 nodes (e.g. band_seed); empty: the uniform dγ̄.
    std::vector<double> initial_dgamma;
    /// Optional source term s(x2) (p0): solves dσ21 = G dγ + B1|dγ'| + B2 dγ'' - s(x2).
    std::function<double(double)> source;
};

struct GradientSolution {
    bool converged = false;
    std::string diagnostic;  ///< always filled: iterations, residual, reason
    std::vector<double> x2, du1, dgamma, dgamma_p, dgamma_pp;
    std::vector<int> loading;   ///< +1 where dγ > 0 (G^ep,+), -1 where dγ < 0, 0 neutral
    double dsigma21 = 0.0;      ///< p0
    int newton_iterations = 0;  ///< all Newton steps, smoothed and exact stages
    int exact_iterations = 0;   ///< steps of the final (non-smooth) stage
    int active_set_changes = 0;
    int continuation_attempts = 0;  ///< smoothing schedules tried (see continuation_retries)
    double residual_norm = 0.0;     ///< ‖F‖∞ of the exact equations (p0)
    double rcond = 0.0;             ///< reciprocal 1-norm condition estimate of the last Jacobian
    /// max dγ / mean dγ (1 for the uniform solution); 0 when not converged.
    [[nodiscard]] double peak_to_mean() const;
};

/// Never throws for bad numbers: invalid parameters, a singular or ill-conditioned Jacobian,
/// a non-finite value or no convergence give converged = false and a diagnostic, with no NaN in
/// the returned arrays (they hold the last finite iterate, or are empty for invalid input).
GradientSolution solve_gradient_model(const GradientModelParams& params,
                                      const SolverOptions& options = {});

/// A band-like initial guess: dγ̄ (1 + amplitude (φ(x) - mean φ)), φ = exp(-(x/width)²), so that
/// ∫ dγ = dγ̄ L holds exactly under the trapezoid rule. Throws std::invalid_argument for
/// width <= 0 or a non-finite amplitude.
std::vector<double> band_seed(const GradientModelParams& params, int intervals, double amplitude,
                              double width);

}  // namespace demlab::analysis
