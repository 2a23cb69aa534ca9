#include "analysis/correlation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {

Correlation pearson(std::span<const double> x, std::span<const double> y) {
    if (x.size() != y.size()) throw FitError("pearson: x and y differ in length");
    if (x.size() < 4) throw FitError("pearson: needs at least 4 pairs for an interval");
    const double n = static_cast<double>(x.size());
    double mx = 0.0, my = 0.0;
    for (std::size_t i = 0; i < x.size(); ++i) {
        if (!std::isfinite(x[i]) || !std::isfinite(y[i]))
            throw FitError("pearson: non-finite value at pair " + std::to_string(i));
        mx += x[i], my += y[i];
    }
    mx /= n, my /= n;
    double sxx = 0.0, syy = 0.0, sxy = 0.0;  // centred: no cancellation of large means
    for (std::size_t i = 0; i < x.size(); ++i) {
        const double dx = x[i] - mx, dy = y[i] - my;
        sxx += dx * dx, syy += dy * dy, sxy += dx * dy;
    }
    if (!(sxx > 0.0)) throw FitError("pearson: x does not vary");
    if (!(syy > 0.0)) throw FitError("pearson: y does not vary");
    Correlation c;
    c.n = static_cast<int>(x.size());
    c.r = std::clamp(sxy / std::sqrt(sxx * syy), -1.0, 1.0);
    // Fisher's z is near-normal with variance 1/(n - 3); |r| = 1 maps to an interval of one point.
    const double z = std::atanh(std::clamp(c.r, -1.0 + 1e-15, 1.0 - 1e-15));
    const double half = 1.959963984540054 / std::sqrt(n - 3.0);
    c.lo = std::tanh(z - half);
    c.hi = std::tanh(z + half);
    return c;
}

}  // namespace demlab::analysis
