#pragma once
// Microband measures from the void cells' shearing (paper §4.1, Fig. micro_bands): how much of the
// area shears at several times the mean rate, and the spacing and thickness of the pattern.
//
// Spacing and thickness come from the autocorrelation of the shearing field along x2. The field
// f = shear_ratio − its area-weighted mean is sampled on a grid of the cell's reduced coordinates
// (each grid point takes the ratio of the void cell whose centroid is nearest: a Voronoi stand-in
// for the polygons), and C(Δ) = ⟨f(s1, s2) f(s1, s2 + Δ/l2)⟩ / ⟨f²⟩ averages the products over the
// whole grid: the 2D autocorrelation at vertical lags, so short oblique bands count as well as
// bands that cross the cell. For a pattern of parallel bands of thickness t and spacing λ (measured
// along x2), C has its first secondary maximum at λ, and its central peak falls linearly to half
// height at Δ = t (1 − φ)/2, φ = t/λ the bands' share of the area: its full width at half maximum
// is t (1 − φ). The thickness reported is that width over (1 − φ), with φ the area fraction above
// the first threshold (the cells counted as microband). Both are in D50 along x2; for bands
// inclined by θ to x1 the spacing normal to the bands is λ cos θ.

#include <vector>

namespace demlab::analysis {

struct ShearCell {
    double area = 0.0;  ///< D50²
    double x1 = 0.0;    ///< centroid, wrapped into the cell
    double x2 = 0.0;
    double ratio = 0.0;  ///< ∂Δu1/∂x2 over the mean shear increment
};

struct MicrobandOptions {
    double grid = 0.25;    ///< D50, grid spacing of the sampled field
    double max_lag = 0.0;  ///< D50; 0: half the cell height
    double thresholds[2] = {2.0, 3.0};
};

struct MicrobandMeasures {
    double area_fraction_above[2] = {0.0, 0.0};  ///< fraction of area with |ratio| > threshold
    double mean_ratio = 0.0;                     ///< area-weighted (1 for a Series I cell)
    double std_ratio = 0.0;                      ///< area-weighted standard deviation
    /// D50: first secondary maximum of C beyond its first minimum (NaN if there is none).
    double spacing = 0.0;
    double spacing_correlation = 0.0;  ///< C at that maximum
    double correlation_fwhm = 0.0;     ///< D50: full width at half maximum of C's central peak
    /// D50: correlation_fwhm / (1 − area_fraction_above[0]).
    double thickness = 0.0;
    std::vector<double> lags, correlation;  ///< C(Δ) at Δ = 0, h, 2h, ... (h the grid step)
};

/// Throws std::invalid_argument naming the field for non-positive l1, l2, grid or areas, or no
/// cells.
MicrobandMeasures microband_measures(const std::vector<ShearCell>& cells, double l1, double l2,
                                     double offset, const MicrobandOptions& options = {});

}  // namespace demlab::analysis
