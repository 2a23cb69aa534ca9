#pragma once
// Moduli from measured data (paper §5.1 and §6.1): the ordinary least squares line
// y = a + b x with standard errors and Student-t confidence intervals, used for the small-strain
// fit G' ≈ G0 + B2 (γ''/γ), and the microband spacing λ = 2π √(B2/G0) of the linear
// second-gradient model, with its propagated uncertainty.

#include <span>
#include <stdexcept>
#include <string>

namespace demlab::analysis {

/// Thrown when a fit or a derived quantity is not defined; the message names the quantity.
class FitError : public std::invalid_argument {
  public:
    using std::invalid_argument::invalid_argument;
};

struct Interval {
    double lo = 0.0;
    double hi = 0.0;
    [[nodiscard]] bool contains(double v) const { return lo <= v && v <= hi; }
};

/// Result of y = a + b x fitted by ordinary least squares.
struct LineFit {
    int n = 0;                 ///< number of points
    int dof = 0;               ///< n - 2
    double a = 0.0;            ///< intercept
    double b = 0.0;            ///< slope
    double se_a = 0.0;         ///< standard error of a
    double se_b = 0.0;         ///< standard error of b
    double cov_ab = 0.0;       ///< estimated covariance of (a, b)
    double residual_sd = 0.0;  ///< s = sqrt(SSE / (n - 2))
    double r_squared = 0.0;    ///< coefficient of determination (1 when y is constant and fitted)
    double confidence = 0.95;  ///< level of the intervals below
    double t_critical = 0.0;   ///< t_{(1+confidence)/2, n-2}
    Interval ci_a;             ///< a ± t se_a
    Interval ci_b;             ///< b ± t se_b
};

/// OLS fit of y = a + b x. Throws FitError when the sizes differ, there are fewer than 3 points,
/// a value is not finite, x has zero variance, or confidence is not in (0, 1).
LineFit fit_line(std::span<const double> x, std::span<const double> y, double confidence = 0.95);

/// The small-strain fit G' ≈ G0 + B2 (γ''/γ) of paper Eq. (G_gammapp): x = γ''/γ (D50^-2),
/// y = G' (p0). Returns the line fit with a = G0 (p0) and b = B2 (D50² p0).
struct SmallStrainModuli {
    LineFit fit;
    [[nodiscard]] double G0() const { return fit.a; }
    [[nodiscard]] double B2() const { return fit.b; }
};
SmallStrainModuli fit_small_strain_moduli(std::span<const double> gamma_pp_over_gamma,
                                          std::span<const double> G_prime,
                                          double confidence = 0.95);

/// Microband spacing λ = 2π √(B2/G0) with first-order (delta-method) uncertainty.
struct MicrobandSpacing {
    double lambda = 0.0;     ///< D50
    double se_lambda = 0.0;  ///< standard error from se(G0), se(B2), cov(G0, B2)
    Interval ci;             ///< λ ± t se_lambda (t from the fit, or the normal 1.96-like value)
};

/// Throws FitError naming "B2/G0" when B2/G0 <= 0 or an input is not finite.
/// `t_critical` scales the interval (e.g. LineFit::t_critical); standard errors must be >= 0.
MicrobandSpacing microband_spacing(double G0, double B2, double se_G0 = 0.0, double se_B2 = 0.0,
                                   double cov_G0_B2 = 0.0, double t_critical = 1.959963984540054);

/// λ from a small-strain fit, carrying its covariance and t quantile.
MicrobandSpacing microband_spacing(const SmallStrainModuli& moduli);

}  // namespace demlab::analysis
