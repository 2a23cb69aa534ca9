#pragma once
// Series III campaign analysis (paper §2.6 and §5): every slice of a sinusoid run is a sample that
// is loaded proportionally, so its ratios γ''/γ and γ'/γ stay fixed while γ grows. Samples are
// folded onto one quadrant of the phase space by the material's objectivity and isotropy,
//     σ21(γ, γ', γ'') = σ21(γ, −γ', γ'')   (γ' → |γ'|)
//     σ21(γ, γ', γ'') = −σ21(−γ, γ', −γ'')  (γ < 0: (γ, γ'', σ21) → −(γ, γ'', σ21)),
// binned by the ratios γ''D50²/γ and |γ'D50/γ|, and averaged (up to 128 samples per curve) on a
// common strain grid with standard errors.
//
// Units: lengths in D50, so γ' is in 1/D50 and γ'' in 1/D50²; stresses in p0.

#include <cstddef>
#include <span>
#include <vector>

namespace demlab::analysis {

/// One state of the phase space and the stress measured there.
struct PhasePoint {
    double gamma = 0.0;
    double gamma_p = 0.0;
    double gamma_pp = 0.0;
    double sigma21 = 0.0;
};

/// The §2.6 image of a point in the quadrant γ ≥ 0, γ' ≥ 0. The two identities hold exactly for
/// a point and its images (tests), so a folded sample loses nothing but the sign.
PhasePoint fold(const PhasePoint& p);

/// Linear interpolation of y(x) at g inside [x.front(), x.back()] (x non-decreasing, not empty;
/// g below x.front() gives y.front(), beyond x.back() y.back()).
double interpolate(const std::vector<double>& x, const std::vector<double>& y, double g);

/// A folded sample: one slice of one run, γ increasing from its first point.
struct FoldedCurve {
    double ratio_pp = 0.0;  ///< γ''/γ (1/D50²), median over the points with |γ| > min_gamma
    double ratio_p = 0.0;   ///< |γ'/γ| (1/D50)
    std::vector<double> gamma, sigma21;
};

/// Folds the history of one slice. The sign of γ at the end decides the fold (a proportional
/// path keeps it); points with |γ| <= min_gamma do not enter the ratios (γ = 0 at the start: the
/// ratios are undefined there, which is not an error). Throws FitError (moduli_fit.hpp) when the
/// arrays differ in length, are shorter than 2, hold a non-finite value, never exceed min_gamma,
/// or when γ changes sign after exceeding min_gamma (not a proportional path).
FoldedCurve fold_curve(std::span<const double> gamma, std::span<const double> gamma_p,
                       std::span<const double> gamma_pp, std::span<const double> sigma21,
                       double min_gamma = 1e-6);

/// Mean curve of the samples whose ratios fall in one bin: on each grid strain, the mean of
/// σ21 over the samples that reach it (linear interpolation), its standard error (sd/√m; 0 for a
/// single sample) and the sample count m.
struct AveragedCurve {
    double ratio_pp_lo = 0.0, ratio_pp_hi = 0.0;
    double ratio_p_lo = 0.0, ratio_p_hi = 0.0;
    std::size_t samples = 0;  ///< samples in the bin (at most max_samples, first ones kept)
    std::vector<double> gamma, mean, standard_error;
    std::vector<std::size_t> count;
};

/// Bins by [edges_pp[i], edges_pp[i+1]) × [edges_p[j], edges_p[j+1]) and averages each non-empty
/// bin on `gamma_grid` (increasing). Throws FitError naming the argument when edges are not
/// increasing or have fewer than 2 values, the grid is empty or not increasing, or max_samples is
/// 0.
std::vector<AveragedCurve> average_curves(std::span<const FoldedCurve> curves,
                                          std::span<const double> edges_pp,
                                          std::span<const double> edges_p,
                                          std::span<const double> gamma_grid,
                                          std::size_t max_samples = 128);

}  // namespace demlab::analysis
