#pragma once
// The CSV files the figures are drawn from (and that a reader can re-plot): Series II's mean
// curve, Series III's averaged curves per ratio bin, the small-strain moduli with their fit, and
// Table 2 per γo.

#include <filesystem>

#include "reproduce/measurements.hpp"

namespace demlab::reproduce {

/// Writes series_ii.csv, series_iii_bins.csv, small_strain_moduli.csv, small_strain_fit.csv,
/// rotations.csv, strengths.csv, sigma21_plane.csv and table2.csv into `dir` (created). Throws
/// std::runtime_error naming a file it cannot write.
void write_csv_tables(const Measurements& m, const std::filesystem::path& dir);

}  // namespace demlab::reproduce
