// Series III (paper §5.1, Fig. Gammapp): every slice folded onto one quadrant, binned by γ''/γ
// (one bin per shape n) and |γ'/γ|, averaged per bin; and the hardening by a negative γ'': the
// slope of σ21 at a common strain against γ''/γ over the shapes (Series II as γ''/γ = 0).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

namespace {
// Bin edges around the distinct ratios (negative, one per shape): midpoints between neighbours,
// half a gap beyond the ends, the last edge at half the smallest ratio (Series II's 0 is apart).
std::vector<double> edges_around(std::vector<double> ratios) {
    std::sort(ratios.begin(), ratios.end());
    std::vector<double> e;
    if (ratios.empty()) return e;
    e.push_back(ratios.size() > 1 ? ratios[0] - 0.5 * (ratios[1] - ratios[0]) : 1.5 * ratios[0]);
    for (std::size_t i = 0; i + 1 < ratios.size(); ++i)
        e.push_back(0.5 * (ratios[i] + ratios[i + 1]));
    e.push_back(0.5 * ratios.back());
    return e;
}

double value_at(const analysis::AveragedCurve& c, double gamma, double& se) {
    for (std::size_t i = 0; i < c.gamma.size(); ++i)
        if (std::abs(c.gamma[i] - gamma) < 1e-12 && c.count[i] > 0) {
            se = c.standard_error[i];
            return c.mean[i];
        }
    return NAN;
}

// Fig. Gammap_3's looped contours (SeriesIII::loop_level_*) from the folded curves of one shape.
void measure_loops(const std::vector<analysis::FoldedCurve>& curves, double gamma_max,
                   SeriesIII& out) {
    // Finer |γ'D50/γ| bins than the report's three: the paper's figure draws a radial line for
    // each ratio. At n = 8 on 96 slices and six phases every bin holds slices of 1–3 phases.
    const std::vector<double> edges_p = {0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.7, 1.0, 1.5};
    const std::vector<double> edges_pp = {-1e9, 1e9};
    std::vector<double> grid;
    for (int i = 0; i <= 100; ++i) grid.push_back(gamma_max * i / 100.0);
    const auto bins = analysis::average_curves(curves, edges_pp, edges_p, grid, curves.size());
    double high = -INFINITY, low = -INFINITY, steepest_peak = NAN;
    for (const auto& b : bins) {  // in order of increasing |γ'D50/γ|
        // Read each path only as far as all of its samples reach, so the end is a mean, too.
        std::size_t reach = 0;
        while (reach < b.gamma.size() && b.count[reach] == b.samples) ++reach;
        if (reach < 5) continue;  // a path that barely strains draws no contour
        double peak = -INFINITY;
        for (std::size_t k = 0; k < reach; ++k) peak = std::max(peak, b.mean[k]);
        high = std::max(high, peak);
        low = std::max(low, b.mean[reach - 1]);
        steepest_peak = peak;
        ++out.loop_bins;
    }
    if (out.loop_bins < 2) {
        out.why_not_loops = "fewer than two |γ'D50/γ| bins reach five grid strains";
        return;
    }
    low = std::max(low, steepest_peak);
    if (!(low < high)) {
        char buf[160];
        std::snprintf(buf, sizeof buf,
                      "no level closes inside the explored plane: the paths end (or the steepest "
                      "peaks) at σ21/p0 = %.3f, above the highest peak %.3f",
                      low, high);
        out.why_not_loops = buf;
        return;
    }
    out.loop_level_low = estimate_of({low});
    out.loop_level_high = estimate_of({high});
}
}  // namespace

SeriesIII measure_series_iii(const std::vector<PayloadData>& runs, const SeriesII& reference,
                             const ScaleSettings& s) {
    SeriesIII out;
    out.runs = static_cast<int>(runs.size());
    std::vector<analysis::FoldedCurve> curves;
    std::map<int, std::vector<double>> ratio_by_n;
    std::vector<int> curve_n;
    for (const auto& r : runs)
        for (const auto& sl : r.slices) {
            try {
                curves.push_back(
                    analysis::fold_curve(sl.gamma, sl.gamma_p, sl.gamma_pp, sl.sigma21));
                curve_n.push_back(r.spec["loading"]["n"].get<int>());
                ratio_by_n[curve_n.back()].push_back(curves.back().ratio_pp);
            } catch (const analysis::FitError&) {
                ++out.skipped;
            }
        }
    out.samples = curves.size();
    std::vector<double> ratios;
    for (auto& [n, v] : ratio_by_n) {
        std::sort(v.begin(), v.end());
        ratios.push_back(v[v.size() / 2]);
    }
    out.edges_pp = edges_around(ratios);
    out.edges_p = {0.0, k_zero_first_gradient, 0.4, 1e9};
    if (out.edges_pp.size() < 2) {
        out.why_not = "no Series III samples";
        return out;
    }
    // The grid includes gamma_ref exactly; slices with γ' ≈ 0 reach about gamma_max_iii.
    out.gamma_ref = 0.8 * s.gamma_max_iii;
    std::vector<double> grid;
    for (int i = 0; i <= 40; ++i) grid.push_back(s.gamma_max_iii * i / 40.0);
    grid[32] = out.gamma_ref;
    out.bins = analysis::average_curves(curves, out.edges_pp, out.edges_p, grid);

    std::vector<double> x, y;
    double se = 0.0;
    // Series II at the same strain (its own grid): interpolate its mean curve.
    const auto& ref = reference.sigma21;
    for (std::size_t i = 0; i + 1 < ref.gamma.size(); ++i)
        if (ref.gamma[i] <= out.gamma_ref && out.gamma_ref <= ref.gamma[i + 1]) {
            const double t = (out.gamma_ref - ref.gamma[i]) / (ref.gamma[i + 1] - ref.gamma[i]);
            x.push_back(0.0);
            y.push_back(ref.mean[i] + t * (ref.mean[i + 1] - ref.mean[i]));
            break;
        }
    for (const auto& b : out.bins) {
        if (b.ratio_p_lo != 0.0) continue;  // γ' ≈ 0 only, as in Fig. Gammapp
        const double v = value_at(b, out.gamma_ref, se);
        if (!std::isfinite(v)) continue;
        const auto r = std::find_if(ratios.begin(), ratios.end(), [&](double q) {
            return b.ratio_pp_lo <= q && q < b.ratio_pp_hi;
        });
        x.push_back(r != ratios.end() ? *r : 0.5 * (b.ratio_pp_lo + b.ratio_pp_hi));
        y.push_back(v);
    }
    // Slices with |γ'D50/γ| >= 0.4 sit near sin θ = 0 and never reach gamma_ref: compare them at
    // a fifth of gamma_max_iii (1 % at full scale), which those of n >= 2 reach.
    out.gamma_steep = grid[8];
    if (ref.gamma.size() > 1 && ref.gamma.back() >= out.gamma_steep) {
        const double ii_steep = analysis::interpolate(ref.gamma, ref.mean, out.gamma_steep);
        std::vector<double> excess;
        for (const auto& b : out.bins) {
            if (b.ratio_p_lo != 0.4) continue;
            const double v = value_at(b, out.gamma_steep, se);
            if (std::isfinite(v) && std::isfinite(ii_steep)) excess.push_back(v - ii_steep);
        }
        out.steep_gradient_excess = estimate_of(excess);
    }
    out.loop_n = ratio_by_n.rbegin()->first;
    std::vector<analysis::FoldedCurve> largest;
    for (std::size_t i = 0; i < curves.size(); ++i)
        if (curve_n[i] == out.loop_n) largest.push_back(curves[i]);
    measure_loops(largest, s.gamma_max_iii, out);
    try {
        out.hardening = analysis::fit_line(x, y);
    } catch (const analysis::FitError& e) {
        out.why_not = std::string("hardening slope: ") + e.what();
    }
    return out;
}

}  // namespace demlab::reproduce
