// Series II: the reference σ21–γ curve (mean over the seeds), its peak, and the largest dilation
// rate dεv/dγ (εv = ln(A/A0), dilation positive; paper §5.4 "as large as 0.30 γ̇").
#include <algorithm>
#include <cmath>

#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

namespace {
// Largest least-squares slope of y(x) over windows spanning `width` of x (at least 5 points).
double max_windowed_slope(const std::vector<double>& x, const std::vector<double>& y,
                          double width) {
    double best = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < x.size(); ++i) {
        std::size_t j = i;
        while (j < x.size() && (x[j] - x[i] < width || j - i < 4)) ++j;
        if (j >= x.size()) break;
        try {
            const auto f = analysis::fit_line(std::span(x).subspan(i, j - i + 1),
                                              std::span(y).subspan(i, j - i + 1));
            best = std::max(best, f.b);
        } catch (const analysis::FitError&) {
        }
    }
    return std::isfinite(best) ? best : std::numeric_limits<double>::quiet_NaN();
}
}  // namespace

SeriesII measure_series_ii(const std::vector<PayloadData>& runs, const ScaleSettings& s) {
    SeriesII out;
    out.gamma_max = s.gamma_max_ii;
    std::vector<analysis::FoldedCurve> curves;
    std::vector<double> peaks, at_peak, dilation;
    for (const auto& r : runs) {
        analysis::FoldedCurve c;
        c.gamma = r.gamma;
        c.sigma21 = r.sigma21;
        curves.push_back(std::move(c));
        peaks.push_back(r.summary.value("peak_sigma21", NAN));
        at_peak.push_back(r.summary.value("gamma_at_peak", NAN));
        dilation.push_back(max_windowed_slope(r.gamma, r.volumetric_strain, 0.1 * s.gamma_max_ii));
    }
    out.runs = static_cast<int>(runs.size());
    out.peak_sigma21 = estimate_of(peaks);
    out.gamma_at_peak = estimate_of(at_peak);
    out.max_dilation_rate = estimate_of(dilation);
    for (const double g : s.gamma_o) {
        std::vector<double> slopes;
        for (const auto& r : runs) {
            const double b = windowed_slope(r.gamma, r.sigma21, g, k_stage_slope_half_width, 5);
            if (std::isfinite(b)) slopes.push_back(b);
        }
        out.slope_at_gamma_o.push_back({g, estimate_of(slopes)});
    }
    if (curves.empty()) return out;
    std::vector<double> grid;
    for (int i = 0; i <= 60; ++i) grid.push_back(s.gamma_max_ii * i / 60.0);
    const std::vector<double> edges{-1.0, 1.0};
    const auto bins = analysis::average_curves(curves, edges, std::vector<double>{0.0, 1.0}, grid);
    if (!bins.empty()) out.sigma21 = bins.front();
    return out;
}

}  // namespace demlab::reproduce
