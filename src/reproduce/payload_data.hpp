#pragma once
// Reading the parts of a payload the reproduction analyses: its spec and summary, time series,
// and the per-slice histories of the profiles (rows = output steps, columns = slices).

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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

/// Slope of y against x by least squares over the points with |x| <= x_limit; NaN with fewer
/// than 3 such points.
double initial_slope(const std::vector<double>& x, const std::vector<double>& y, double x_limit);

}  // namespace demlab::reproduce
