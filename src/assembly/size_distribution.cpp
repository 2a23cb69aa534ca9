#include "assembly/size_distribution.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>

#include "assembly/random.hpp"

namespace demlab::assembly {

namespace {
// Integral of d^e over [a, b].
double power_integral(double a, double b, double e) {
    if (std::abs(e + 1.0) < 1e-12) return std::log(b / a);
    return (std::pow(b, e + 1.0) - std::pow(a, e + 1.0)) / (e + 1.0);
}
}  // namespace

double area_median_exponent(double d_min, double d_max) {
    if (!(d_min > 0.0 && d_min < 1.0 && d_max > 1.0))
        throw std::invalid_argument("assembly.generate: need 0 < d_min < 1 < d_max (in D50)");
    // Area below 1 minus half the total area: decreasing in k (larger k moves area upwards).
    auto excess = [&](double k) {
        return power_integral(d_min, 1.0, k + 2.0) - 0.5 * power_integral(d_min, d_max, k + 2.0);
    };
    double lo = -40.0, hi = 40.0;
    for (int it = 0; it < 200; ++it) {
        const double mid = 0.5 * (lo + hi);
        (excess(mid) > 0.0 ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

double area_weighted_median(std::vector<double> d) {
    std::sort(d.begin(), d.end());
    double total = 0.0;
    for (double x : d) total += x * x;
    double acc = 0.0;
    for (double x : d) {
        acc += x * x;
        if (acc >= 0.5 * total) return x;
    }
    return d.back();
}

std::vector<double> sample_diameters(std::size_t n, double d_min, double d_max,
                                     std::uint64_t seed) {
    const double k = area_median_exponent(d_min, d_max);
    Random rng(seed);
    std::vector<double> d(n);
    const double e = k + 1.0;
    for (auto& x : d) {
        const double u = rng.uniform();
        if (std::abs(e) < 1e-12) {
            x = d_min * std::pow(d_max / d_min, u);
        } else {
            const double a = std::pow(d_min, e), b = std::pow(d_max, e);
            x = std::pow(a + u * (b - a), 1.0 / e);
        }
    }
    const double median = area_weighted_median(d);
    for (auto& x : d) x /= median;
    return d;
}

}  // namespace demlab::assembly
