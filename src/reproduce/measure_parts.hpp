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

/// Series I from its payload files (void cells and strain profiles).
SeriesI measure_series_i(const std::vector<std::filesystem::path>& runs, const ScaleSettings& s);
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
/// Where Series I's and Series II's mean σ21 curves part (SeriesComparison).
SeriesComparison compare_series_i_ii(const std::vector<PayloadData>& series_ii,
                                     const std::vector<std::filesystem::path>& series_i);

}  // namespace demlab::reproduce
