#include "analysis/rotations.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {

double rotation_ratio(std::span<const double> gamma, std::span<const double> rotation_mean) {
    if (gamma.size() != rotation_mean.size())
        throw FitError("rotation_ratio: gamma and rotation_mean differ in length");
    double num = 0.0, den = 0.0;
    for (std::size_t i = 0; i < gamma.size(); ++i) {
        if (!std::isfinite(gamma[i]) || !std::isfinite(rotation_mean[i]))
            throw FitError("rotation_ratio: non-finite value at slice " + std::to_string(i));
        const double field = -0.5 * gamma[i];
        num += rotation_mean[i] * field;
        den += field * field;
    }
    if (!(den > 0.0)) throw FitError("rotation_ratio: no slice is strained");
    return num / den;
}

namespace {
double median_of(std::vector<double> v) {
    const std::size_t h = v.size() / 2;
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h), v.end());
    const double upper = v[h];
    if (v.size() % 2) return upper;
    return 0.5 * (upper + *std::max_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(h)));
}
}  // namespace

SpinSpread spin_spread(std::span<const double> rotation_increments, double shear_increment) {
    const std::size_t n = rotation_increments.size();
    if (n < 2) throw FitError("spin_spread: needs at least 2 rotation increments");
    if (!std::isfinite(shear_increment) || shear_increment == 0.0)
        throw FitError("spin_spread: the shear increment must be finite and non-zero");
    double mean = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        if (!std::isfinite(rotation_increments[i]))
            throw FitError("spin_spread: non-finite increment at " + std::to_string(i));
        mean += rotation_increments[i];
    }
    mean /= static_cast<double>(n);
    double ss = 0.0;
    for (double v : rotation_increments) ss += (v - mean) * (v - mean);
    const std::vector<double> values(rotation_increments.begin(), rotation_increments.end());
    const double centre = median_of(values);
    std::vector<double> deviation;
    for (double v : values) deviation.push_back(std::abs(v - centre));
    const double field = 0.5 * std::abs(shear_increment);
    return {std::sqrt(ss / static_cast<double>(n - 1)) / field,
            1.482602218505602 * median_of(deviation) / field};
}

}  // namespace demlab::analysis
