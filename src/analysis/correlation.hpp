#pragma once
// Pearson's correlation with its Fisher-z interval: the temporal coherence of local strengths
// (paper §5.6 compares the strengths of 96 samples at 1 % and 4 % strain: r = 0.54).

#include <span>

namespace demlab::analysis {

struct Correlation {
    int n = 0;
    double r = 0.0;
    double lo = 0.0, hi = 0.0;  ///< 95 % interval: tanh(atanh r ± 1.96 / √(n − 3))
    /// A symmetric standard error for tables that quote mean ± s.e.: (hi − lo) / (2 · 1.96).
    double standard_error() const { return (hi - lo) / (2.0 * 1.959963984540054); }
};

/// Throws FitError (moduli_fit.hpp) naming the argument when the sizes differ, there are fewer
/// than 4 pairs, a value is not finite, or x or y does not vary.
Correlation pearson(std::span<const double> x, std::span<const double> y);

}  // namespace demlab::analysis
