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

// Orientation and thickness normal to the bands (issue 25): the same sampled field f, its 2D
// autocorrelation C(Δ) = ⟨f(x) f(x + Δ)⟩ / ⟨f²⟩ on the grid's lags with |Δ| ≤ window (direct sums,
// periodic through the sheared cell: lag (di, dj) is di l1/n1 e1 + dj (offset, l2)/n2), and the
// central peak's region above half height, read along 180 rays (C bilinear between lags; r(ψ) the
// first crossing of ½, or the window when there is none). The band direction θ is the major axis
// of that region's second moments, M = Σ_ψ r(ψ)⁴/4 û û Δψ; the full widths at half maximum are
// 2 r along θ and along its normal. For bands of thickness t, area share φ and normal period λ,
// C(δ) = 1 − |δ| / (t (1 − φ)) for normal lags |δ| ≤ min(t, λ − t) (the overlap t − |δ| of a band
// with its shift, over λ, less φ², over the variance φ (1 − φ)), so the normal FWHM is t (1 − φ)
// and thickness_normal = FWHM / (1 − φ), φ the area share above options.threshold. The null: the
// same cells with their ratios permuted (seeded Fisher–Yates on mt19937_64, so deterministic
// everywhere), measured by the same procedure and averaged over options.permutations: what cell
// size and shape alone give.

struct MicrobandAxesOptions {
    double grid = 0.25;      ///< D50, grid spacing of the sampled field
    double window = 5.0;     ///< D50, largest lag |Δ| (clamped to half the smaller cell side)
    double threshold = 2.0;  ///< |ratio| above which a cell counts toward the area share φ
    int permutations = 4;    ///< null fields averaged (0: no null)
    unsigned long long seed = 1;
};

struct MicrobandAxes {
    double theta = 0.0;             ///< degrees in (−90, 90]: band direction to x1, anticlockwise
    double fwhm_normal = 0.0;       ///< D50, C's full width at half maximum normal to the bands
    double fwhm_along = 0.0;        ///< D50, the same along the bands (2 window when truncated)
    bool along_truncated = false;   ///< C stays above ½ along θ out to the window
    double area_share = 0.0;        ///< φ
    double thickness_normal = 0.0;  ///< D50, fwhm_normal / (1 − φ)
    double anisotropy = 0.0;        ///< fwhm_along / fwhm_normal
    /// The null (ratios permuted among the cells), mean and standard deviation over permutations.
    double null_thickness_normal = 0.0, null_thickness_normal_sd = 0.0;
    double null_anisotropy = 0.0, null_anisotropy_sd = 0.0;
    double null_fwhm_along = 0.0;
    double window = 0.0;  ///< D50, the window used
};

/// All fields NaN (null ones too) when the sampled field is uniform. Throws std::invalid_argument
/// naming the field for non-positive l1, l2, options.grid or options.window, a non-finite offset
/// or options.threshold, negative options.permutations, no cells, or a cell with non-positive area
/// or a non-finite centroid or ratio.
MicrobandAxes microband_axes(const std::vector<ShearCell>& cells, double l1, double l2,
                             double offset, const MicrobandAxesOptions& options = {});

}  // namespace demlab::analysis
