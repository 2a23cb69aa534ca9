// Small-strain moduli (paper §5.3.1, Fig. G_gammap_pp): G' = ∂σ21/∂γ at the start of loading for
// each shape n, from the slices where γ' ≈ 0, then G' ≈ G0 + B2 γ''/γ fitted over the shapes and
// the microband spacing λ = 2π√(B2/G0) (§6.1).
#include <algorithm>
#include <cmath>
#include <map>

#include "analysis/phase_fold.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

namespace {
struct Samples {
    std::vector<double> G, ratio;
};

// A γ' ≈ 0 slice of a moduli run of shape n, folded once and read at every window.
struct ZeroGradientCurve {
    int n = 0;
    analysis::FoldedCurve curve;
};

// The slices of a run whose |γ'D50/γ| lies in [ratio_lo, ratio_hi).
void add_curves(const PayloadData& run, int n, std::vector<ZeroGradientCurve>& out,
                double ratio_lo = 0.0, double ratio_hi = k_zero_first_gradient) {
    for (const auto& sl : run.slices) {
        analysis::FoldedCurve c;
        try {
            c = analysis::fold_curve(sl.gamma, sl.gamma_p, sl.gamma_pp, sl.sigma21);
        } catch (const analysis::FitError&) {
            continue;  // a slice at sin θ = 0 never strains
        }
        if (ratio_lo <= c.ratio_p && c.ratio_p < ratio_hi && !c.gamma.empty())
            out.push_back({n, std::move(c)});
    }
}

// G' of each slice over 0 <= γ <= limit, by shape.
std::map<int, Samples> samples_by_shape(const std::vector<ZeroGradientCurve>& curves,
                                        double limit) {
    std::map<int, Samples> by_n;
    for (const auto& [n, c] : curves) {
        // A run that stops short of the window has no G' over it. The slice mean of γ at a
        // γ' = 0 level is sinc(πn/M) of the peak, 1.1 % short at n = 8 on 96 slices: 5 % slack.
        if (std::abs(c.gamma.back()) < 0.95 * limit) continue;
        // Output strains land a hair off the multiples of their interval: 1 % of slack keeps the
        // sample at the window's end in it.
        const double G = initial_slope(c.gamma, c.sigma21, limit * 1.01);
        if (!std::isfinite(G)) continue;
        by_n[n].G.push_back(G);
        by_n[n].ratio.push_back(c.ratio_pp);
    }
    return by_n;
}

std::vector<ModulusWindow> modulus_windows(const std::vector<PayloadData>& series_ii,
                                           const ScaleSettings& s) {
    std::vector<ModulusWindow> out;
    for (double f : kModulusWindowFactors) {
        ModulusWindow w;
        w.strain = f * s.small_strain_limit;
        std::vector<double> slopes, secants;
        for (const auto& r : series_ii) {
            if (r.gamma.empty() || r.gamma.back() < w.strain * (1 - 1e-9)) continue;
            // Output strains land a hair off the multiples of their interval: 1 % of slack keeps
            // the sample at the window's end in it (at 1e-4 the slope otherwise had 2 points).
            const double slope = initial_slope(r.gamma, r.sigma21, w.strain * 1.01);
            // Within the check's 1e-9 the last sample stands for the window's end.
            const double at_end =
                analysis::interpolate(r.gamma, r.sigma21, std::min(w.strain, r.gamma.back()));
            if (std::isfinite(slope)) slopes.push_back(slope);
            if (std::isfinite(at_end)) secants.push_back(at_end / w.strain);
        }
        if (slopes.empty() && secants.empty()) continue;  // the runs stop short of this window
        w.slope = estimate_of(slopes);
        w.secant = estimate_of(secants);
        out.push_back(w);
    }
    return out;
}

double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? NAN : v[v.size() / 2];
}

std::vector<ModulusPoint> points_of(const std::map<int, Samples>& by_n) {
    std::vector<ModulusPoint> out;
    for (const auto& [n, samples] : by_n) {
        ModulusPoint p;
        p.n = n;
        p.ratio_pp = n == 0 ? 0.0 : median(samples.ratio);
        p.G = estimate_of(samples.G);
        out.push_back(p);
    }
    return out;
}

// G' ≈ G0 + B2 γ''/γ over the shapes' mean G'.
std::optional<analysis::SmallStrainModuli> fit_points(const std::vector<ModulusPoint>& points,
                                                      std::string& why_not) {
    std::vector<double> x, y;
    for (const auto& p : points) x.push_back(p.ratio_pp), y.push_back(p.G.mean);
    try {
        return analysis::fit_small_strain_moduli(x, y);
    } catch (const analysis::FitError& e) {
        why_not = e.what();
        return std::nullopt;
    }
}
}  // namespace

SmallStrain measure_small_strain(const std::vector<PayloadData>& series_ii,
                                 const std::vector<PayloadData>& series_iii,
                                 const ScaleSettings& s) {
    SmallStrain out;
    out.windows = modulus_windows(series_ii, s);
    std::vector<ZeroGradientCurve> curves;
    for (const auto& r : series_ii) add_curves(r, 0, curves);
    for (const auto& r : series_iii) add_curves(r, r.spec["loading"]["n"].get<int>(), curves);
    out.points = points_of(samples_by_shape(curves, s.small_strain_limit));
    out.fit = fit_points(out.points, out.why_not);
    if (out.fit) {
        try {
            out.spacing = analysis::microband_spacing(*out.fit);
        } catch (const analysis::FitError& e) {
            out.why_not = e.what();
        }
    }
    // §5.3.1: "At the start of loading, the first strain gradient had no discernible effect
    // upon the material stiffness." Within one shape γ''/γ is fixed, so G' of its slices at
    // 0.1 <= |γ'D50/γ| < 0.4 against G' of its γ' ≈ 0 slices isolates γ'.
    std::vector<ZeroGradientCurve> steeper;
    for (const auto& r : series_iii)
        add_curves(r, r.spec["loading"]["n"].get<int>(), steeper, k_zero_first_gradient,
                   k_moderate_first_gradient);
    const auto flat = samples_by_shape(curves, s.small_strain_limit);
    std::vector<double> change;
    for (const auto& [n, samples] : samples_by_shape(steeper, s.small_strain_limit)) {
        const auto f = flat.find(n);
        if (n == 0 || f == flat.end()) continue;
        const double g_flat = estimate_of(f->second.G).mean;
        change.push_back(estimate_of(samples.G).mean / g_flat - 1.0);
        ++out.first_gradient_shapes;
    }
    out.first_gradient_effect = estimate_of(change);
    if (change.empty())
        out.why_not_first_gradient =
            "no shape has slices with 0.1 <= |γ'D50/γ| < 0.4 that reach "
            "the small-strain window";
    // The paper gives no window for G0 and G' falls fast with it: the fit at every window.
    for (double f : kModulusWindowFactors) {
        WindowFit w;
        w.strain = f * s.small_strain_limit;
        std::string why;
        w.fit = fit_points(points_of(samples_by_shape(curves, w.strain)), why);
        if (w.fit) out.window_fits.push_back(w);
    }
    return out;
}

}  // namespace demlab::reproduce
