#pragma once
// Averages of a sinusoid over bins. A mean over a bin of width 1/bins (in s = x2/l2) of
// cos(2 pi n s - phi) is the value at the bin centre times sinc(pi n / bins); a mean with a linear
// hat of half-width 1/bins (two boxes convolved) carries the square of that factor. Comparing a
// binned measurement with the point value of the target would read this bias as a tracking error
// (0.6% of B for n = 8 on 128 slices), and a controller that drives hat means to point values would
// overshoot the field's amplitude by the inverse factor.

#include <cmath>

namespace demlab::measure {

/// sinc(pi n / bins): ratio of the bin mean of a mode-n cosine to its value at the bin centre.
inline double box_average_factor(int n, int bins) {
    const double x = M_PI * n / bins;
    return x == 0.0 ? 1.0 : std::sin(x) / x;
}

/// The same for the linear hat weights of width 2 / nodes used by the body-force controller.
inline double hat_average_factor(int n, int nodes) {
    const double f = box_average_factor(n, nodes);
    return f * f;
}

}  // namespace demlab::measure
