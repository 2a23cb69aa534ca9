#pragma once
// Student's t distribution: the regularized incomplete beta function, the t CDF and its quantile.
// Used for the confidence intervals of the moduli fits (no external statistics library).

namespace demlab::analysis {

/// Regularized incomplete beta I_x(a, b) for a, b > 0 and x in [0, 1] (continued fraction, Lentz).
/// Throws std::invalid_argument outside that domain.
double regularized_incomplete_beta(double a, double b, double x);

/// P(T <= t) for T ~ Student t with nu > 0 degrees of freedom.
double student_t_cdf(double t, double nu);

/// The t with P(T <= t) = p, for p in (0, 1) and nu > 0 (bisection on the CDF to ~1e-13).
double student_t_quantile(double p, double nu);

}  // namespace demlab::analysis
