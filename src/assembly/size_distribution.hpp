#pragma once
// Disk diameters for the paper's assembly: "randomly distributed within 0.45–1.40 D50". With D50
// the area-weighted median (see METHOD §0), a number density p(d) ∝ d^k on [d_min, d_max] is used,
// with k solved so that the area-weighted median is exactly 1 (k ≈ -1.38 for 0.45–1.40).

#include <cstdint>
#include <vector>

namespace demlab::assembly {

/// Exponent k of p(d) ∝ d^k on [d_min, d_max] whose area-weighted median is 1.
/// Requires 0 < d_min < 1 < d_max.
double area_median_exponent(double d_min, double d_max);

/// n diameters drawn from that law with the given seed, then scaled so that the sample's own
/// area-weighted median is exactly 1 (D50 is the unit of length).
std::vector<double> sample_diameters(std::size_t n, double d_min, double d_max, std::uint64_t seed);

/// Area-weighted median of a set of diameters.
double area_weighted_median(std::vector<double> diameters);

}  // namespace demlab::assembly
