// §4.2, Fig. compare_con_uncon: where the unconstrained (Series I) and constrained (Series II)
// stress-strain curves part.
#include <algorithm>
#include <cmath>

#include "analysis/phase_fold.hpp"
#include "reproduce/measure_parts.hpp"
#include "store/payload_reader.hpp"

namespace demlab::reproduce {
namespace {

constexpr double k_grid = 1e-4;  // the campaign's output interval

// The runs' mean σ21 on the grid 0, k_grid, ... up to the shortest run's end.
std::vector<double> mean_curve(
    const std::vector<std::pair<std::vector<double>, std::vector<double>>>& runs,
    std::size_t points) {
    std::vector<double> mean(points, 0.0);
    for (const auto& [g, s] : runs)
        for (std::size_t k = 0; k < points; ++k)
            mean[k] += analysis::interpolate(g, s, static_cast<double>(k) * k_grid) /
                       static_cast<double>(runs.size());
    return mean;
}

}  // namespace

SeriesComparison compare_series_i_ii(const std::vector<PayloadData>& series_ii,
                                     const std::vector<std::filesystem::path>& series_i) {
    SeriesComparison out;
    std::vector<std::pair<std::vector<double>, std::vector<double>>> i_runs, ii_runs;
    for (const auto& r : series_ii)
        if (r.gamma.size() > 2) ii_runs.emplace_back(r.gamma, r.sigma21);
    for (const auto& path : series_i) {
        try {
            const auto p = store::PayloadReader::open(path);
            auto g = p.read("/timeseries/gamma").data, s = p.read("/timeseries/sigma21").data;
            if (g.size() > 2) i_runs.emplace_back(std::move(g), std::move(s));
        } catch (const std::exception& e) {
            out.why_not = path.filename().string() + ": " + e.what();
        }
    }
    if (i_runs.empty() || ii_runs.empty()) {
        if (out.why_not.empty()) out.why_not = "needs Series I and Series II runs";
        return out;
    }
    double end = INFINITY;
    for (const auto* runs : {&i_runs, &ii_runs})
        for (const auto& [g, s] : *runs) end = std::min(end, g.back());
    const auto points = static_cast<std::size_t>(std::floor(end / k_grid)) + 1;
    const auto a = mean_curve(i_runs, points), b = mean_curve(ii_runs, points);
    // Walk back from the end while Series II stays above by more than the threshold.
    std::size_t k = points;
    while (k > 0 && b[k - 1] - a[k - 1] > k_stresses_part) --k;
    if (k == points) {
        out.why_not = "Series II is not above Series I at the end of the runs";
        return out;
    }
    out.stresses_diverge_from = estimate_of({static_cast<double>(k) * k_grid});
    std::size_t first = 0;
    while (first < points && !(b[first] - a[first] > k_stresses_part)) ++first;
    out.stresses_part_at = estimate_of({static_cast<double>(first) * k_grid});
    return out;
}

}  // namespace demlab::reproduce
