#include "analysis/gradient_model.hpp"

#include <Eigen/Sparse>
#include <Eigen/SparseLU>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <utility>

namespace demlab::analysis {

// ---------------------------------------------------------------------------------------------
// PiecewiseLinear

namespace {

bool well_formed(const PiecewiseLinear& f) {
    if (f.x.empty() || f.x.size() != f.y.size()) return false;
    for (std::size_t k = 0; k < f.x.size(); ++k) {
        if (!std::isfinite(f.x[k]) || !std::isfinite(f.y[k])) return false;
        if (k > 0 && !(f.x[k] > f.x[k - 1])) return false;
    }
    return true;
}

// Index k of the segment [x[k], x[k+1]] holding `at` (right-continuous), for at inside the range.
std::size_t segment(const PiecewiseLinear& f, double at) {
    const auto it = std::upper_bound(f.x.begin(), f.x.end(), at);
    const auto k = static_cast<std::size_t>(it - f.x.begin());
    return std::min(k == 0 ? 0 : k - 1, f.x.size() - 2);
}

}  // namespace

double PiecewiseLinear::value(double at) const {
    if (x.size() == 1 || at <= x.front()) return y.front();
    if (at >= x.back()) return y.back();
    const std::size_t k = segment(*this, at);
    const double t = (at - x[k]) / (x[k + 1] - x[k]);
    return y[k] + t * (y[k + 1] - y[k]);
}

double PiecewiseLinear::slope(double at) const {
    if (x.size() == 1 || at < x.front() || at >= x.back()) return 0.0;
    const std::size_t k = segment(*this, at);
    return (y[k + 1] - y[k]) / (x[k + 1] - x[k]);
}

double PiecewiseLinear::integral(double a, double b) const {
    if (a == b) return 0.0;
    if (a > b) return -integral(b, a);
    if (x.size() == 1) return y.front() * (b - a);
    // Breakpoints inside (a, b), then trapezoids (exact for a linear integrand).
    double total = 0.0;
    double lo = a;
    for (double xk : x) {
        if (xk <= lo) continue;
        if (xk >= b) break;
        total += 0.5 * (value(lo) + value(xk)) * (xk - lo);
        lo = xk;
    }
    total += 0.5 * (value(lo) + value(b)) * (b - lo);
    return total;
}

// ---------------------------------------------------------------------------------------------
// Presets

PiecewiseLinear paper_B1_coupled() {
    const double t04 = std::atan(0.4);  // |dγ'| D50 / dγ = 0.4
    const double pi = std::numbers::pi;
    return {{0.0, t04, 0.5 * pi, pi - t04, pi}, {0.0, -3.0, -14.0, -11.0, 0.0}};
}

GradientModelParams band_initiation_params(double weak_half_width) {
    GradientModelParams p;
    p.name = "band_initiation (Fig. profiles_vs_theory a)";
    p.L = 67.0;
    p.gamma_o = 0.016;
    p.dgamma_bar = 0.005;
    p.G_plus = PiecewiseLinear::constant(3.0);
    p.G_minus = 100.0;
    p.B2_plus = -100.0;
    p.B2_minus = -16.0;
    p.B1 = paper_B1_coupled();
    p.has_weak_zone = true;
    p.weak_zone = {0.0, weak_half_width, -1.0};
    return p;
}

GradientModelParams model1_params() {
    GradientModelParams p;
    p.name = "model1 (Series IV B2, Fig. profiles_vs_theory b)";
    p.L = 67.0;
    p.gamma_o = 0.020;
    p.dgamma_bar = 0.005;
    p.G_plus = {{0.016, 0.027, 0.040}, {3.0, 0.0, -1.0}};
    p.G_minus = 100.0;
    p.B2_plus = -100.0;
    p.B2_minus = -16.0;
    p.B1 = paper_B1_coupled();
    return p;
}

GradientModelParams model2_params() {
    GradientModelParams p = model1_params();
    p.name = "model2 (band-inferred B2, Fig. profiles_vs_theory b)";
    p.B2_plus = -30.0;
    p.B2_minus = -6.0;
    return p;
}

GradientModelParams with_prior_band(GradientModelParams params, double amplitude, double width) {
    if (!(width > 0.0) || !std::isfinite(amplitude) || !(params.L > 0.0)) {
        throw std::invalid_argument("with_prior_band: need width > 0, finite amplitude, L > 0");
    }
    const int n = std::max(4, static_cast<int>(std::ceil(4.0 * params.L)));
    const double h = params.L / n;
    PiecewiseLinear prof;
    double mean = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double xi = i * h;
        prof.x.push_back(xi);
        prof.y.push_back(std::exp(-(xi / width) * (xi / width)));
        mean += (i == 0 || i == n ? 0.5 : 1.0) * prof.y.back() * h;
    }
    mean /= params.L;
    for (double& v : prof.y) {
        v = params.gamma_o + amplitude * (v - mean);
        if (v < 0.0) throw std::invalid_argument("with_prior_band: gamma_o(x2) would be < 0");
    }
    params.gamma_o_profile = std::move(prof);
    params.name += " + prior band";
    return params;
}

std::vector<double> band_seed(const GradientModelParams& params, int intervals, double amplitude,
                              double width) {
    if (!(width > 0.0) || !std::isfinite(width) || !std::isfinite(amplitude)) {
        throw std::invalid_argument("band_seed: need width > 0 and a finite amplitude");
    }
    const int n = std::max(intervals, 1);
    const double h = params.L / n;
    std::vector<double> phi(static_cast<std::size_t>(n) + 1);
    double mean = 0.0;
    for (int i = 0; i <= n; ++i) {
        const double xi = i * h / width;
        phi[static_cast<std::size_t>(i)] = std::exp(-xi * xi);
        mean += (i == 0 || i == n ? 0.5 : 1.0) * phi[static_cast<std::size_t>(i)] * h;
    }
    mean /= params.L;
    for (double& v : phi) v = params.dgamma_bar * (1.0 + amplitude * (v - mean));
    return phi;
}

double GradientSolution::peak_to_mean() const {
    if (!converged || dgamma.size() < 2) return 0.0;
    const double h = x2[1] - x2[0];
    const double length = x2.back() - x2.front();
    double integral = 0.0;
    for (std::size_t i = 0; i < dgamma.size(); ++i) {
        integral += (i == 0 || i + 1 == dgamma.size() ? 0.5 : 1.0) * dgamma[i] * h;
    }
    const double mean = integral / length;
    if (mean == 0.0) return 0.0;
    return *std::max_element(dgamma.begin(), dgamma.end()) / mean;
}

// ---------------------------------------------------------------------------------------------
// Solver

namespace {

using SpMat = Eigen::SparseMatrix<double>;
using Vec = Eigen::VectorXd;

std::string fmt(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3e", v);
    return buf;
}

// |x| ≈ sqrt(x² + ε²) - ε and max(x, 0) ≈ (x + |x|_ε)/2; ε = 0 is the exact function with the
// generalized derivative sign(0) = 0, i.e. the mean of the two one-sided moduli at a kink.
struct Smoothing {
    double eps = 0.0;
    [[nodiscard]] double abs(double v) const {
        return eps > 0.0 ? std::sqrt(v * v + eps * eps) - eps : std::fabs(v);
    }
    [[nodiscard]] double dabs(double v) const {
        if (eps > 0.0) return v / std::sqrt(v * v + eps * eps);
        return v > 0.0 ? 1.0 : (v < 0.0 ? -1.0 : 0.0);
    }
    [[nodiscard]] double pos(double v) const { return 0.5 * (v + abs(v)); }
    [[nodiscard]] double dpos(double v) const { return 0.5 * (1.0 + dabs(v)); }
};

struct Problem {
    explicit Problem(const GradientModelParams& params) : p(params) {}
    const GradientModelParams& p;
    int n = 0;  // intervals
    double h = 0.0;
    double strain_scale = 0.0;    // |dγ̄|
    double modulus_scale = 0.0;   // p0
    std::vector<char> weak;       // node in the weak zone
    std::vector<double> gamma_o;  // accumulated strain at the node
    std::vector<double> source;   // s(x_i)
    std::vector<double> weight;   // trapezoid weights (times h)

    [[nodiscard]] int size() const { return n + 2; }

    // Loading part Φ_i(m) = ∫_{γo}^{γo+m} G^ep,+ and its derivative.
    [[nodiscard]] std::pair<double, double> loading(int i, double m) const {
        if (weak[static_cast<std::size_t>(i)]) {
            return {p.weak_zone.G_plus * m, p.weak_zone.G_plus};
        }
        const double go = gamma_o[static_cast<std::size_t>(i)];
        return {p.G_plus.integral(go, go + m), p.G_plus.value(go + m)};
    }

    // F(z) with z = (dγ_0..dγ_N, dσ21); fills J when asked.
    void evaluate(const Vec& z, const Smoothing& sg, const Smoothing& sq, const Smoothing& sr,
                  Vec& F, SpMat* J) const {
        const double inv_h2 = 1.0 / (h * h);
        const double inv_2h = 0.5 / h;
        const double ds = z[n + 1];
        std::vector<Eigen::Triplet<double>> trip;
        if (J != nullptr) trip.reserve(static_cast<std::size_t>(6 * (n + 1) + n + 1));
        F.resize(size());
        for (int i = 0; i <= n; ++i) {
            const double g = z[i];
            const double gm = i == 0 ? z[1] : z[i - 1];
            const double gp = i == n ? z[n - 1] : z[i + 1];
            const bool end = i == 0 || i == n;
            const double q = end ? 0.0 : (gp - gm) * inv_2h;
            const double r = (gp - 2.0 * g + gm) * inv_h2;

            // G^ep term: G- (g - m) + Φ(m), m = max(g, 0).
            const double m = sg.pos(g);
            const double dm = sg.dpos(g);
            const auto [phi, gplus] = loading(i, m);
            const double t_g = p.G_minus * (g - m) + phi;
            const double dt_g = p.G_minus * (1.0 - dm) + gplus * dm;

            // B1 term: B1(θ) |q|, θ = atan2(|q|, g).
            const double s = sq.abs(q);
            const double dsq = sq.dabs(q);
            const double den = g * g + s * s;
            double t_b1 = 0.0, dt_b1_g = 0.0, dt_b1_q = 0.0;
            if (den > 0.0) {
                const double theta = std::atan2(s, g);
                const double b = p.B1.value(theta);
                const double bt = p.B1.slope(theta);
                t_b1 = b * s;
                dt_b1_g = -bt * s * s / den;
                dt_b1_q = (b + bt * g * s / den) * dsq;
            } else {
                dt_b1_q = p.B1.value(0.5 * std::numbers::pi) * dsq;
            }

            // B2^ep term: B2- (r - m_r) + B2+ m_r, m_r = max(r, 0).
            const double mr = sr.pos(r);
            const double dmr = sr.dpos(r);
            const double t_b2 = p.B2_minus * (r - mr) + p.B2_plus * mr;
            const double dt_b2 = p.B2_minus * (1.0 - dmr) + p.B2_plus * dmr;

            F[i] = t_g + t_b1 + t_b2 - ds - source[static_cast<std::size_t>(i)];
            if (J != nullptr) {
                trip.emplace_back(i, i, dt_g + dt_b1_g - 2.0 * dt_b2 * inv_h2);
                if (i == 0) {
                    trip.emplace_back(i, 1, 2.0 * dt_b2 * inv_h2);
                } else if (i == n) {
                    trip.emplace_back(i, n - 1, 2.0 * dt_b2 * inv_h2);
                } else {
                    trip.emplace_back(i, i + 1, dt_b2 * inv_h2 + dt_b1_q * inv_2h);
                    trip.emplace_back(i, i - 1, dt_b2 * inv_h2 - dt_b1_q * inv_2h);
                }
                trip.emplace_back(i, n + 1, -1.0);
            }
        }
        // Constraint ∫ dγ = dγ̄ L, scaled to a stress.
        double integral = 0.0;
        for (int i = 0; i <= n; ++i) integral += weight[static_cast<std::size_t>(i)] * z[i];
        F[n + 1] = modulus_scale * (integral / p.L - p.dgamma_bar);
        if (J != nullptr) {
            for (int i = 0; i <= n; ++i) {
                trip.emplace_back(n + 1, i,
                                  modulus_scale * weight[static_cast<std::size_t>(i)] / p.L);
            }
            J->resize(size(), size());
            J->setFromTriplets(trip.begin(), trip.end());
            J->makeCompressed();
        }
    }
};

// Reciprocal 1-norm condition estimate (Hager / Higham) from a factorised matrix.
double rcond_estimate(const SpMat& A, Eigen::SparseLU<SpMat>& lu) {
    const Eigen::Index n = A.rows();
    double norm_a = 0.0;
    for (Eigen::Index j = 0; j < A.outerSize(); ++j) {
        double col = 0.0;
        for (SpMat::InnerIterator it(A, j); it; ++it) col += std::fabs(it.value());
        norm_a = std::max(norm_a, col);
    }
    if (!(norm_a > 0.0)) return 0.0;
    Vec x = Vec::Constant(n, 1.0 / static_cast<double>(n));
    double est = 0.0;
    for (int it = 0; it < 5; ++it) {
        const Vec y = lu.solve(x);
        if (!y.allFinite()) return 0.0;
        est = y.lpNorm<1>();
        Vec xi(n);
        for (Eigen::Index k = 0; k < n; ++k) xi[k] = y[k] >= 0.0 ? 1.0 : -1.0;
        const Vec zt = lu.transpose().solve(xi);
        if (!zt.allFinite()) return 0.0;
        Eigen::Index j = 0;
        const double zmax = zt.cwiseAbs().maxCoeff(&j);
        if (zmax <= zt.dot(x)) break;
        x.setZero();
        x[j] = 1.0;
    }
    // Hager's estimate is a lower bound and can miss a null vector that is orthogonal to the
    // symmetric vectors it starts from (as cosine modes are to a constant); a deterministic
    // irregular right-hand side catches those.
    Vec r(n);
    for (Eigen::Index k = 0; k < n; ++k) {
        const auto kd = static_cast<double>(k);
        r[k] = std::sin(1.618033988749895 * kd * kd + 0.5 * kd + 0.3);
    }
    const Vec yr = lu.solve(r);
    if (!yr.allFinite()) return 0.0;
    est = std::max(est, yr.lpNorm<1>() / r.lpNorm<1>());
    if (!(est > 0.0) || !std::isfinite(est)) return 0.0;
    return 1.0 / (norm_a * est);
}

std::string validate(const GradientModelParams& p, const SolverOptions& o) {
    auto finite = [](double v) { return std::isfinite(v); };
    if (!finite(p.L) || !(p.L > 0.0)) return "L must be finite and > 0";
    if (!finite(p.gamma_o) || p.gamma_o < 0.0) return "gamma_o must be finite and >= 0";
    if (!p.gamma_o_profile.x.empty() || !p.gamma_o_profile.y.empty()) {
        if (!well_formed(p.gamma_o_profile)) {
            return "gamma_o_profile must be finite with x increasing";
        }
        for (double v : p.gamma_o_profile.y) {
            if (v < 0.0) return "gamma_o_profile values must be >= 0";
        }
    }
    if (!finite(p.dgamma_bar)) return "dgamma_bar must be finite";
    if (!finite(p.G_minus)) return "G_minus must be finite";
    if (!finite(p.B2_plus) || !finite(p.B2_minus)) return "B2_plus and B2_minus must be finite";
    if (!well_formed(p.G_plus)) return "G_plus curve must be non-empty, finite, x increasing";
    if (!well_formed(p.B1)) return "B1 table must be non-empty, finite, theta increasing";
    if (p.has_weak_zone) {
        const WeakZone& w = p.weak_zone;
        if (!finite(w.x_begin) || !finite(w.x_end) || !finite(w.G_plus) || w.x_begin > w.x_end) {
            return "weak zone must be finite with x_begin <= x_end";
        }
    }
    if (o.intervals < 4) return "intervals must be >= 4";
    if (!(o.eps_start > 0.0) || !(o.eps_factor > 0.0 && o.eps_factor < 1.0) || !(o.eps_min > 0.0) ||
        !finite(o.eps_start) || !finite(o.eps_min)) {
        return "smoothing schedule needs eps_start > 0, eps_min > 0, 0 < eps_factor < 1";
    }
    if (!(o.tolerance > 0.0) || !(o.rcond_min >= 0.0)) {
        return "tolerance must be > 0 and rcond_min >= 0";
    }
    if (o.max_newton_per_stage < 1 || o.max_exact_iterations < 1 || o.max_full_steps < 0 ||
        o.continuation_retries < 0) {
        return "iteration caps must be >= 1 (max_full_steps >= 0)";
    }
    if (!o.initial_dgamma.empty()) {
        if (o.initial_dgamma.size() != static_cast<std::size_t>(o.intervals) + 1) {
            return "initial_dgamma must have intervals + 1 values";
        }
        for (double v : o.initial_dgamma) {
            if (!finite(v)) return "initial_dgamma holds a non-finite value";
        }
    }
    return {};
}

}  // namespace

GradientSolution solve_gradient_model(const GradientModelParams& params,
                                      const SolverOptions& options) {
    GradientSolution out;
    if (const std::string bad = validate(params, options); !bad.empty()) {
        out.diagnostic = "invalid parameters: " + bad;
        return out;
    }
    Problem pb(params);
    pb.n = options.intervals;
    pb.h = params.L / pb.n;
    pb.strain_scale = params.dgamma_bar != 0.0 ? std::fabs(params.dgamma_bar) : 1e-3;
    double ms = std::fabs(params.G_minus);
    for (double v : params.G_plus.y) ms = std::max(ms, std::fabs(v));
    if (params.has_weak_zone) ms = std::max(ms, std::fabs(params.weak_zone.G_plus));
    for (double v : params.B1.y) ms = std::max(ms, std::fabs(v) / params.L);
    ms = std::max({ms, std::fabs(params.B2_plus) / (params.L * params.L),
                   std::fabs(params.B2_minus) / (params.L * params.L)});
    pb.modulus_scale = ms > 0.0 ? ms : 1.0;
    const auto nodes = static_cast<std::size_t>(pb.n) + 1;
    pb.weak.assign(nodes, 0);
    pb.gamma_o.assign(nodes, params.gamma_o);
    pb.source.assign(nodes, 0.0);
    pb.weight.assign(nodes, pb.h);
    pb.weight.front() = pb.weight.back() = 0.5 * pb.h;
    for (std::size_t i = 0; i < nodes; ++i) {
        const double xi = static_cast<double>(i) * pb.h;
        if (params.has_weak_zone) {
            pb.weak[i] = xi >= params.weak_zone.x_begin && xi <= params.weak_zone.x_end ? 1 : 0;
        }
        if (!params.gamma_o_profile.x.empty()) pb.gamma_o[i] = params.gamma_o_profile.value(xi);
        if (options.source) {
            pb.source[i] = options.source(xi);
            if (!std::isfinite(pb.source[i])) {
                out.diagnostic = "invalid parameters: source term is not finite at x2 = " + fmt(xi);
                return out;
            }
        }
    }

    // Initial iterate: the given or uniform dγ, and the dσ that best fits it.
    Vec z(pb.size());
    for (std::size_t i = 0; i < nodes; ++i) {
        z[static_cast<Eigen::Index>(i)] =
            options.initial_dgamma.empty() ? params.dgamma_bar : options.initial_dgamma[i];
    }
    z[pb.n + 1] = 0.0;
    Vec F;
    const double S = pb.strain_scale;
    {
        Smoothing exact{0.0};
        pb.evaluate(z, exact, exact, exact, F, nullptr);
        z[pb.n + 1] = F.head(pb.n + 1).mean();  // F_i = T_i - 0 - s_i
    }

    const double tol_exact = options.tolerance * pb.modulus_scale * S;
    const double tol_stage = std::max(1e-8, options.tolerance) * pb.modulus_scale * S;
    SpMat J;
    Eigen::SparseLU<SpMat> lu;
    Vec Fnew, ztry;
    std::string failure;
    double last_rcond = 0.0;

    auto sign_pattern = [&](const Vec& v) {
        std::vector<signed char> pat(nodes * 3);
        for (int i = 0; i <= pb.n; ++i) {
            const double g = v[i];
            const double gm = i == 0 ? v[1] : v[i - 1];
            const double gp = i == pb.n ? v[pb.n - 1] : v[i + 1];
            const double q = (i == 0 || i == pb.n) ? 0.0 : gp - gm;
            const double r = gp - 2.0 * g + gm;
            auto sg = [](double a) -> signed char { return a > 0.0 ? 1 : (a < 0.0 ? -1 : 0); };
            pat[3 * static_cast<std::size_t>(i)] = sg(g);
            pat[3 * static_cast<std::size_t>(i) + 1] = sg(q);
            pat[3 * static_cast<std::size_t>(i) + 2] = sg(r);
        }
        return pat;
    };

    // One damped Newton solve at smoothing eps (0 = exact). Returns true when ‖F‖∞ <= tol.
    auto newton = [&](double eps_rel, int max_it, double tol, bool exact_stage) -> bool {
        const Smoothing sg{eps_rel * S}, sq{eps_rel * S}, sr{eps_rel * S};
        std::vector<signed char> pattern = sign_pattern(z);
        int full_steps_left = options.max_full_steps;
        for (int it = 0; it <= max_it; ++it) {
            pb.evaluate(z, sg, sq, sr, F, &J);
            if (!F.allFinite()) {
                failure = "non-finite residual";
                return false;
            }
            const double fn = F.lpNorm<Eigen::Infinity>();
            if (fn <= tol) return true;
            if (it == max_it) break;
            lu.compute(J);
            if (lu.info() != Eigen::Success) {
                failure = "singular Jacobian (SparseLU: " + lu.lastErrorMessage() + ")";
                return false;
            }
            last_rcond = rcond_estimate(J, lu);
            if (last_rcond < options.rcond_min) {
                failure = "ill-conditioned Jacobian (rcond " + fmt(last_rcond) + " < " +
                          fmt(options.rcond_min) + ")";
                return false;
            }
            const Vec dz = lu.solve(-F);
            if (!dz.allFinite()) {
                failure = "non-finite Newton step";
                return false;
            }
            // Backtracking on ½‖F‖² (Armijo with the Newton direction).
            const double merit = F.squaredNorm();
            double alpha = 1.0;
            bool accepted = false;
            for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
                ztry = z + alpha * dz;
                pb.evaluate(ztry, sg, sq, sr, Fnew, nullptr);
                if (Fnew.allFinite() && Fnew.squaredNorm() <= (1.0 - 1e-4 * alpha) * merit) {
                    accepted = true;
                    break;
                }
            }
            ++out.newton_iterations;
            if (exact_stage) ++out.exact_iterations;
            if (!accepted) {
                // Piecewise-linear (active-set) systems often need a step across a kink that
                // raises the residual first: allow a few full, non-monotone steps.
                if (full_steps_left == 0) {
                    failure =
                        "line search failed (no decrease of the residual along the Newton step)";
                    return false;
                }
                --full_steps_left;
                ztry = z + dz;
            }
            z = ztry;
            std::vector<signed char> now = sign_pattern(z);
            if (now != pattern) {
                ++out.active_set_changes;
                pattern = std::move(now);
            }
        }
        failure = "iteration limit (" + std::to_string(max_it) + ") reached";
        return false;
    };

    // Continuation ε -> 0, then the exact stage. A path that ends in a failed line search or an
    // iteration limit is retried from the start with a gentler schedule (factor^(1/2) each time);
    // a hard failure (singular or ill-conditioned Jacobian, non-finite value) is final.
    auto soft = [](const std::string& why) {
        return why.rfind("iteration limit", 0) == 0 || why.rfind("line search", 0) == 0;
    };
    const Vec z_start = z;
    std::string stage_note;
    bool ok = false;
    int attempts = 0;
    double factor = options.eps_factor;
    for (int attempt = 0; attempt <= options.continuation_retries; ++attempt) {
        ++attempts;
        z = z_start;
        failure.clear();
        stage_note.clear();
        ok = true;
        for (double eps = options.eps_start; eps >= options.eps_min * (1.0 - 1e-12);
             eps *= factor) {
            if (!newton(eps, options.max_newton_per_stage, tol_stage, false)) {
                // A smoothed stage only guides the iterate: a slow one is passed on to the next.
                if (!soft(failure)) {
                    stage_note = " at smoothing eps = " + fmt(eps) + " |dgamma_bar|";
                    ok = false;
                    break;
                }
            }
            failure.clear();
        }
        if (ok) {
            ok = newton(0.0, options.max_exact_iterations, tol_exact, true);
            if (!ok) stage_note = " in the exact (non-smooth) stage";
        }
        if (ok || !soft(failure) || attempt == options.continuation_retries) break;
        factor = std::sqrt(factor);
    }
    out.continuation_attempts = attempts;
    if (ok) {
        // A root whose Jacobian is singular is not isolated (a bifurcation point, or a continuum
        // of solutions): report it rather than pass one of them off as the answer.
        const Smoothing exact{0.0};
        pb.evaluate(z, exact, exact, exact, F, &J);
        lu.compute(J);
        if (lu.info() != Eigen::Success) {
            failure = "singular Jacobian (SparseLU: " + lu.lastErrorMessage() + ")";
            last_rcond = 0.0;
        } else {
            last_rcond = rcond_estimate(J, lu);
            if (last_rcond < options.rcond_min) {
                failure = "ill-conditioned Jacobian (rcond " + fmt(last_rcond) + " < " +
                          fmt(options.rcond_min) + ")";
            }
        }
        if (!failure.empty()) {
            ok = false;
            stage_note =
                " at the solution: the root is not isolated (bifurcation point or "
                "non-unique solution)";
        }
    }

    // Report the exact residual of the last iterate; keep only finite values.
    {
        Smoothing exact{0.0};
        pb.evaluate(z, exact, exact, exact, F, nullptr);
    }
    const bool finite = z.allFinite() && F.allFinite();
    out.residual_norm = finite ? F.lpNorm<Eigen::Infinity>() : 0.0;
    out.rcond = last_rcond;
    out.converged = ok && finite && out.residual_norm <= tol_exact;
    if (finite) {
        out.x2.resize(nodes);
        out.dgamma.resize(nodes);
        out.dgamma_p.resize(nodes);
        out.dgamma_pp.resize(nodes);
        out.du1.resize(nodes);
        out.loading.resize(nodes);
        for (std::size_t i = 0; i < nodes; ++i) {
            const auto k = static_cast<Eigen::Index>(i);
            const double g = z[k];
            const double gm = i == 0 ? z[1] : z[k - 1];
            const double gp = i + 1 == nodes ? z[k - 1] : z[k + 1];
            out.x2[i] = static_cast<double>(i) * pb.h;
            out.dgamma[i] = g;
            out.dgamma_p[i] = (i == 0 || i + 1 == nodes) ? 0.0 : (gp - gm) / (2.0 * pb.h);
            out.dgamma_pp[i] = (gp - 2.0 * g + gm) / (pb.h * pb.h);
            out.du1[i] = i == 0 ? 0.0 : out.du1[i - 1] + 0.5 * pb.h * (z[k - 1] + g);
            out.loading[i] = g > 0.0 ? 1 : (g < 0.0 ? -1 : 0);
        }
        out.dsigma21 = z[pb.n + 1];
    }
    std::string head = out.converged ? "converged" : "not converged: ";
    if (!out.converged) {
        if (!finite) {
            head += "non-finite iterate";
        } else if (!failure.empty()) {
            head += failure + stage_note;
        } else {
            head += "residual above tolerance" + stage_note;
        }
    }
    out.diagnostic = head + "; " + std::to_string(out.continuation_attempts) +
                     " continuation attempt(s), last eps factor " + fmt(factor) + ", " +
                     std::to_string(out.newton_iterations) + " Newton steps (" +
                     std::to_string(out.exact_iterations) + " exact), " +
                     std::to_string(out.active_set_changes) + " active-set changes, residual " +
                     fmt(out.residual_norm) + " p0 (tolerance " + fmt(tol_exact) + "), rcond " +
                     fmt(out.rcond) + ", N = " + std::to_string(pb.n);
    return out;
}

}  // namespace demlab::analysis
