#pragma once
// Reading the parts of a payload the reproduction analyses: its spec and summary, time series,
// and the per-slice histories of the profiles (rows = output steps, columns = slices).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "analysis/incremental_moduli.hpp"

namespace demlab::reproduce {

struct SliceHistory {
    std::vector<double> gamma, gamma_p, gamma_pp, sigma21;
};

struct PayloadData {
    nlohmann::json spec, summary;
    std::vector<double> gamma, sigma21, volumetric_strain;  ///< /timeseries
    std::vector<SliceHistory> slices;                       ///< from the imposed measures
};

/// Throws store::Error or std::runtime_error naming the file when it is unreadable.
PayloadData read_payload(const std::filesystem::path& path);

/// The increment a Series IV run's condition imposed at its reading levels (from its canonical
/// spec) and dσ21 from its summary; the measured increments agree with it to the percent
/// (tests/protocol/series_iv_increment_test.cpp). Throws nlohmann::json errors when a field is
/// missing.
analysis::IncrementSample imposed_increment(const nlohmann::json& spec,
                                            const nlohmann::json& summary);

/// Slope of y against x by least squares over the points with |x| <= x_limit; NaN with fewer
/// than 3 such points.
double initial_slope(const std::vector<double>& x, const std::vector<double>& y, double x_limit);

}  // namespace demlab::reproduce
