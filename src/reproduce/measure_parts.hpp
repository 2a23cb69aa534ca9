#pragma once
// The per-series parts of measure() (measurements.hpp), each in its own file.

#include <filesystem>
#include <limits>
#include <span>
#include <vector>

#include "reproduce/measurements.hpp"
#include "reproduce/payload_data.hpp"

namespace demlab::reproduce {

/// Only slices whose first gradient is this small (|γ'D50/γ| < this) enter G' and the curves of
/// Fig. Gammapp: the paper took them "at locations x2 at which Γ' was zero".
inline constexpr double k_zero_first_gradient = 0.1;
/// The upper end of the moderate first gradients compared with those in §5.3.1's G' check:
/// slices up to it reach the small-strain window in the moduli runs (their γ is |sin θ| of the
/// peak, and |γ'D50/γ| = 0.4 is sin θ = 0.7 at n = 8).
inline constexpr double k_moderate_first_gradient = 0.4;

/// Series I from its payload files (void cells and strain profiles).
SeriesI measure_series_i(const std::vector<std::filesystem::path>& runs, const ScaleSettings& s);
/// σ21/p0 at γ̄ = from + length less at from, each the mean of the outputs within
/// ±k_stress_window of it; NaN when the run ends before from + length + k_stress_window.
double stress_change(const std::vector<double>& gamma, const std::vector<double>& sigma21,
                     double from, double length);
SeriesII measure_series_ii(const std::vector<PayloadData>& runs, const ScaleSettings& s);
/// Series II runs give the n = 0 point (their slices are samples with γ'' = γ' = 0).
SmallStrain measure_small_strain(const std::vector<PayloadData>& series_ii,
                                 const std::vector<PayloadData>& series_iii,
                                 const ScaleSettings& s);
SeriesIII measure_series_iii(const std::vector<PayloadData>& runs, const SeriesII& reference,
                             const ScaleSettings& s);
/// Rotations, spins, the spread of strengths and dilatancy of the Series III runs; `edges_p`
/// are SeriesIII's |γ'/γ| bins (the strength groups).
SeriesIIILocal measure_series_iii_local(const std::vector<PayloadData>& runs,
                                        const std::vector<double>& edges_p);
SeriesIV measure_series_iv(const std::vector<PayloadData>& runs);
/// §6.2.2's band model with the moduli of `ii` and `iv` (BandModel).
BandModel measure_band_model(const SeriesII& ii, const SeriesIV& iv, const ScaleSettings& s);
/// Where Series I's and Series II's mean σ21 curves part (SeriesComparison).
SeriesComparison compare_series_i_ii(const std::vector<PayloadData>& series_ii,
                                     const std::vector<std::filesystem::path>& series_i);

}  // namespace demlab::reproduce
