#pragma once
// Disk diameters for the paper's assembly: "randomly distributed within 0.45–1.40 D50". With D50
// the area-weighted median, two laws on [d_min, d_max] (docs/physics.md, "Particle sizes"):
//
// - power_law (the default, every packing made so far): number density p(d) ∝ d^k, k solved so
//   that the area-weighted median is exactly 1 (k ≈ -1.38 for 0.45–1.40). Its mean d² is
//   0.717 D50²: a 10,020-disk cell at e = 0.172 and l2 = 2.5 l1 is 128.6 D50 high.
// - paper_cell_height: a truncated log-normal number density, p(d) ∝ exp(-(ln d - μ)²/2σ²)/d,
//   with μ setting the area-weighted median to 1 and σ the mean d² to the value that makes the
//   paper's cell "about 134 particle diameters" high (10,020 disks, e = 0.172, l2 = 2.5 l1:
//   0.779 D50²), which also gives its γ''D50²/γ = −(2π 8/134)² = −0.140 at n = 8. The power law
//   is this family's σ → ∞ limit (the density's log-slope is then constant), so the law widens
//   the present one by the least that the paper's three numbers (range, median, height) need.

#include <cstdint>
#include <vector>

namespace demlab::assembly {

enum class SizeLaw { power_law, paper_cell_height };
const char* size_law_name(SizeLaw law);

/// The mean d² (D50²) that makes a cell of `particles` disks at void ratio e with l2 = aspect l1
/// `height` D50 high: 4 height² / (aspect (1 + e) particles π).
double mean_square_diameter_for_height(double height, double particles, double void_ratio,
                                       double aspect);

/// Exponent k of p(d) ∝ d^k on [d_min, d_max] whose area-weighted median is 1.
/// Requires 0 < d_min < 1 < d_max.
double area_median_exponent(double d_min, double d_max);

/// The log-normal law's (μ, σ) on [d_min, d_max] with area-weighted median 1 and mean d²
/// `mean_square`. Throws std::invalid_argument when no σ reaches it: the mean d² lies between
/// the power law's (σ → ∞) and 1 (σ → 0).
struct LogNormalSizes {
    double mu = 0.0, sigma = 0.0;
};
LogNormalSizes log_normal_sizes(double d_min, double d_max, double mean_square);

/// Mean d² of the truncated log-normal number density (μ, σ) on [d_min, d_max].
double log_normal_mean_square(double d_min, double d_max, LogNormalSizes law);

/// The law's mean d² (D50²) on [d_min, d_max]: the power law's moment, or the value the paper's
/// cell height fixes for paper_cell_height (the law is built to have it).
double law_mean_square_diameter(SizeLaw law, double d_min, double d_max);

/// n diameters drawn from the law with the given seed (one uniform deviate per disk), then scaled
/// so that the sample's own area-weighted median is exactly 1 (D50 is the unit of length).
std::vector<double> sample_diameters(std::size_t n, double d_min, double d_max, std::uint64_t seed,
                                     SizeLaw law = SizeLaw::power_law);

/// Area-weighted median of a set of diameters.
double area_weighted_median(std::vector<double> diameters);

}  // namespace demlab::assembly
