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
    std::vector<double> gamma, gamma_p, gamma_pp, sigma21;  ///< imposed measures, σ21 (strip)
    std::vector<double> dilation;  ///< measured from the particles: ∂u2/∂x2
};

/// One snapshot's particles, row = particle id: height x2 (wrapped into the cell) and rotation
/// since the reference (ccw +), at driving measure `lambda` with cell height `l2`.
struct Snapshot {
    double lambda = 0.0, l2 = 0.0;
    std::vector<double> y, rotation;
    /// Per particle, from the geometry (analysis::contact_counts); Series III payloads only.
    std::vector<int> contacts;
};

struct PayloadData {
    nlohmann::json spec, summary;
    std::vector<double> gamma, sigma21, volumetric_strain;  ///< /timeseries
    std::vector<double> profile_lambda;                     ///< of each profile row
    std::vector<SliceHistory> slices;                       ///< per slice, one entry per row
    std::vector<Snapshot> snapshots;                        ///< in the order written
};

/// Throws store::Error or std::runtime_error naming the file when it is unreadable.
PayloadData read_payload(const std::filesystem::path& path);

/// The increment a Series IV run's condition imposed at its reading levels (from its canonical
/// spec) and dσ21 from its summary; the measured increments agree with it to the percent
/// (tests/protocol/series_iv_increment_test.cpp). Throws nlohmann::json errors when a field is
/// missing.
analysis::IncrementSample imposed_increment(const nlohmann::json& spec,
                                            const nlohmann::json& summary);

/// Slope of y against x by least squares over the points with |x − centre| <= half_width; NaN
/// with fewer than max(min_points, 3) such points.
double windowed_slope(const std::vector<double>& x, const std::vector<double>& y, double centre,
                      double half_width, std::size_t min_points);

/// Slope of y against x by least squares over the points with |x| <= x_limit; NaN with fewer
/// than 3 such points.
double initial_slope(const std::vector<double>& x, const std::vector<double>& y, double x_limit);

}  // namespace demlab::reproduce
