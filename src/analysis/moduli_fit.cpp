#include "analysis/moduli_fit.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/student_t.hpp"

namespace demlab::analysis {

LineFit fit_line(std::span<const double> x, std::span<const double> y, double confidence) {
    if (x.size() != y.size()) {
        throw FitError("fit_line: x and y differ in length (" + std::to_string(x.size()) + " vs " +
                       std::to_string(y.size()) + ")");
    }
    if (x.size() < 3) {
        throw FitError("fit_line: need at least 3 points for a line with standard errors, got " +
                       std::to_string(x.size()));
    }
    if (!(confidence > 0.0 && confidence < 1.0)) {
        throw FitError("fit_line: confidence level must lie in (0, 1)");
    }
    const auto n = static_cast<double>(x.size());
    double mx = 0.0;
    double my = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        if (!std::isfinite(x[i]) || !std::isfinite(y[i])) {
            throw FitError("fit_line: point " + std::to_string(i) + " is not finite");
        }
        mx += x[i];
        my += y[i];
    }
    mx /= n;
    my /= n;
    // Centred sums (two-pass) for accuracy.
    double sxx = 0.0;
    double sxy = 0.0;
    double syy = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double dx = x[i] - mx;
        const double dy = y[i] - my;
        sxx += dx * dx;
        sxy += dx * dy;
        syy += dy * dy;
    }
    double scale = 0.0;
    for (double v : x) scale = std::max(scale, std::fabs(v));
    if (!(sxx > 1e-24 * n * std::max(scale * scale, 1e-300))) {
        throw FitError("fit_line: x has zero variance (all x equal), the slope is undefined");
    }
    LineFit f;
    f.n = static_cast<int>(x.size());
    f.dof = f.n - 2;
    f.b = sxy / sxx;
    f.a = my - f.b * mx;
    double sse = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double r = y[i] - (f.a + f.b * x[i]);
        sse += r * r;
    }
    const double s2 = sse / f.dof;
    f.residual_sd = std::sqrt(s2);
    f.se_b = std::sqrt(s2 / sxx);
    f.se_a = std::sqrt(s2 * (1.0 / n + mx * mx / sxx));
    f.cov_ab = -mx * s2 / sxx;
    f.r_squared = syy > 0.0 ? 1.0 - sse / syy : 1.0;
    f.confidence = confidence;
    f.t_critical = student_t_quantile(0.5 * (1.0 + confidence), f.dof);
    f.ci_a = {f.a - f.t_critical * f.se_a, f.a + f.t_critical * f.se_a};
    f.ci_b = {f.b - f.t_critical * f.se_b, f.b + f.t_critical * f.se_b};
    return f;
}

SmallStrainModuli fit_small_strain_moduli(std::span<const double> gamma_pp_over_gamma,
                                          std::span<const double> G_prime, double confidence) {
    return {fit_line(gamma_pp_over_gamma, G_prime, confidence)};
}

MicrobandSpacing microband_spacing(double G0, double B2, double se_G0, double se_B2,
                                   double cov_G0_B2, double t_critical) {
    if (!std::isfinite(G0) || !std::isfinite(B2)) {
        throw FitError("microband_spacing: G0 and B2 must be finite");
    }
    if (G0 == 0.0 || !(B2 / G0 > 0.0)) {
        throw FitError("microband_spacing: B2/G0 must be > 0 for a periodic solution (B2 = " +
                       std::to_string(B2) + ", G0 = " + std::to_string(G0) + ")");
    }
    if (!(se_G0 >= 0.0) || !(se_B2 >= 0.0) || !std::isfinite(se_G0) || !std::isfinite(se_B2) ||
        !std::isfinite(cov_G0_B2) || !(t_critical >= 0.0)) {
        throw FitError("microband_spacing: standard errors and t_critical must be finite and >= 0");
    }
    MicrobandSpacing m;
    m.lambda = 2.0 * std::numbers::pi * std::sqrt(B2 / G0);
    // ln λ = const + (ln B2 - ln G0)/2  =>  var(λ)/λ² = (var B2/B2² + var G0/G0² - 2 cov/(B2 G0))/4
    const double rel_var =
        se_B2 * se_B2 / (B2 * B2) + se_G0 * se_G0 / (G0 * G0) - 2.0 * cov_G0_B2 / (B2 * G0);
    m.se_lambda = 0.5 * m.lambda * std::sqrt(std::max(rel_var, 0.0));
    m.ci = {m.lambda - t_critical * m.se_lambda, m.lambda + t_critical * m.se_lambda};
    return m;
}

MicrobandSpacing microband_spacing(const SmallStrainModuli& moduli) {
    const LineFit& f = moduli.fit;
    return microband_spacing(f.a, f.b, f.se_a, f.se_b, f.cov_ab, f.t_critical);
}

}  // namespace demlab::analysis
