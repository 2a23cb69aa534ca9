// Series III's local responses (paper §5.4–§5.6): particle rotations against the mean-field
// rotation and the spread of spins, the spread of local strengths and how little it persists
// from 1 % to 4 % strain, and the dilation rate against the two gradients.
#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

#include "analysis/rotations.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

namespace {
constexpr double k_early = 0.01, k_late = 0.04;  // the paper's two strains (§5.6)

double median(std::vector<double> v) {
    if (v.empty()) return NAN;
    std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
    return v[v.size() / 2];
}

// σ21 of a folded curve at strain g by linear interpolation; NaN beyond its end.
double at_strain(const analysis::FoldedCurve& c, double g) {
    for (std::size_t i = 0; i + 1 < c.gamma.size(); ++i)
        if (c.gamma[i] <= g && g <= c.gamma[i + 1] && c.gamma[i + 1] > c.gamma[i]) {
            const double t = (g - c.gamma[i]) / (c.gamma[i + 1] - c.gamma[i]);
            return c.sigma21[i] + t * (c.sigma21[i + 1] - c.sigma21[i]);
        }
    return NAN;
}

// The last two snapshots of the runs of the largest n (the paper's four tests at n = 8), per
// slice of their profiles: the mean rotation of the particles against the mean-field rotation
// −γ/2, and the spread of their rotation increments (spins times the interval) against the
// mean-field increment |Δγ|/2. Rattlers (fewer than 2 contacts, from the snapshot's geometry)
// are left out: one spins freely, by up to radians over a run, and moves the mean of a slice of
// ~30 particles by more than the mean-field rotation.
void rotations(const std::vector<PayloadData>& runs, SeriesIIILocal& out) {
    std::vector<double> ratio_per_run, spin_per_run, robust_per_run;
    int largest_n = 0;
    for (const auto& r : runs) largest_n = std::max(largest_n, r.spec["loading"]["n"].get<int>());
    for (const auto& r : runs) {
        if (r.spec["loading"]["n"].get<int>() != largest_n) continue;
        if (r.snapshots.size() < 2 || r.slices.empty() || r.profile_lambda.empty()) {
            out.why_not_rotation = "a Series III run without two outputs.snapshots";
            continue;
        }
        const Snapshot &a = r.snapshots[r.snapshots.size() - 2], &b = r.snapshots.back();
        const std::size_t m = r.slices.size();
        // Proportional loading (A = 0): each slice's γ scales with the driving measure.
        const double lambda_end = r.profile_lambda.back();
        std::vector<std::vector<double>> theta(m), spin(m);
        auto rattler = [](const Snapshot& snap, std::size_t id) {
            return id < snap.contacts.size() && snap.contacts[id] < 2;
        };
        for (std::size_t id = 0; id < b.y.size() && id < a.rotation.size(); ++id) {
            if (rattler(b, id)) continue;
            const double s = b.y[id] / b.l2;
            const std::size_t j = std::min(m - 1, static_cast<std::size_t>(std::max(0.0, s) * m));
            theta[j].push_back(b.rotation[id]);
            if (!rattler(a, id)) spin[j].push_back(b.rotation[id] - a.rotation[id]);
        }
        std::vector<double> gamma_b, mean_theta, height, spread_ratio, robust_ratio;
        double top = 0.0;
        for (const auto& sl : r.slices) top = std::max(top, std::abs(sl.gamma.back()));
        for (std::size_t j = 0; j < m; ++j) {
            if (theta[j].size() < 3) continue;
            const double g_end = r.slices[j].gamma.back();
            gamma_b.push_back(g_end * b.lambda / lambda_end);
            mean_theta.push_back(std::accumulate(theta[j].begin(), theta[j].end(), 0.0) /
                                 static_cast<double>(theta[j].size()));
            height.push_back((j + 0.5) / static_cast<double>(m));
            // Spins where the slice is strained at no less than half the run's largest rate.
            if (top > 0.0 && std::abs(g_end) >= 0.5 * top && b.lambda > a.lambda) {
                const auto sp =
                    analysis::spin_spread(spin[j], g_end * (b.lambda - a.lambda) / lambda_end);
                spread_ratio.push_back(sp.sd_ratio), robust_ratio.push_back(sp.robust_ratio);
            }
        }
        try {
            ratio_per_run.push_back(analysis::rotation_ratio(gamma_b, mean_theta));
        } catch (const analysis::FitError& e) {
            out.why_not_rotation = e.what();
            continue;
        }
        if (!spread_ratio.empty()) {
            spin_per_run.push_back(median(spread_ratio));
            robust_per_run.push_back(median(robust_ratio));
        }
        for (std::size_t k = 0; k < gamma_b.size(); ++k)
            out.rotations.push_back({largest_n, r.spec["loading"].value("phi", 0.0), height[k],
                                     mean_theta[k], -0.5 * gamma_b[k]});
    }
    out.rotation_ratio = estimate_of(ratio_per_run);
    out.spin_ratio = estimate_of(spin_per_run);
    out.spin_ratio_robust = estimate_of(robust_per_run);
    if (runs.empty()) out.why_not_rotation = "no Series III runs";
}

void strengths_and_dilatancy(const std::vector<PayloadData>& runs,
                             const std::vector<double>& edges_p, SeriesIIILocal& out) {
    std::map<std::pair<int, int>, std::vector<SeriesIIILocal::StrengthSample>> groups;
    std::vector<double> rate, ratio_p, ratio_pp;
    int smallest_n = 1 << 30;
    for (const auto& r : runs) smallest_n = std::min(smallest_n, r.spec["loading"]["n"].get<int>());
    for (const auto& r : runs) {
        const int n = r.spec["loading"]["n"].get<int>();
        for (const auto& sl : r.slices) {
            analysis::FoldedCurve c;
            try {
                c = analysis::fold_curve(sl.gamma, sl.gamma_p, sl.gamma_pp, sl.sigma21);
            } catch (const analysis::FitError&) {
                continue;  // an unstrained slice: no sample
            }
            if (n == smallest_n) {  // about 20 points of each curve for the contours
                const std::size_t stride = std::max<std::size_t>(1, c.gamma.size() / 20);
                for (std::size_t k = 0; k < c.gamma.size(); k += stride)
                    out.plane.push_back({n, c.gamma[k], c.ratio_p * c.gamma[k], c.sigma21[k]});
            }
            // Dilatancy: ∂u2/∂x2 against |γ| over the upper half of this slice's path.
            const double top = std::abs(sl.gamma.back());
            std::vector<double> g, d;
            for (std::size_t k = 0; k < sl.gamma.size(); ++k)
                if (std::abs(sl.gamma[k]) >= 0.5 * top)
                    g.push_back(std::abs(sl.gamma[k])), d.push_back(sl.dilation[k]);
            try {
                rate.push_back(analysis::fit_line(g, d).b);
                ratio_p.push_back(c.ratio_p), ratio_pp.push_back(c.ratio_pp);
            } catch (const analysis::FitError&) {
            }
            const double s1 = at_strain(c, k_early), s4 = at_strain(c, k_late);
            if (!std::isfinite(s1) || !std::isfinite(s4)) continue;
            const auto bin = std::upper_bound(edges_p.begin(), edges_p.end(), c.ratio_p);
            const int b = static_cast<int>(bin - edges_p.begin());
            groups[{n, b}].push_back({n, c.ratio_p, s1, s4, 0.0, 0.0});
        }
    }
    // Strengths: deviations from the group means, groups of three or more.
    std::vector<double> x, y;
    double ss1 = 0.0, ss4 = 0.0;
    for (auto& [key, g] : groups) {
        if (g.size() < 3) continue;
        double m1 = 0.0, m4 = 0.0;
        for (const auto& s : g) m1 += s.at_1, m4 += s.at_4;
        m1 /= static_cast<double>(g.size()), m4 /= static_cast<double>(g.size());
        for (auto& s : g) {
            s.deviation_1 = s.at_1 - m1, s.deviation_4 = s.at_4 - m4;
            x.push_back(s.deviation_1), y.push_back(s.deviation_4);
            ss1 += s.deviation_1 * s.deviation_1, ss4 += s.deviation_4 * s.deviation_4;
            out.strengths.push_back(s);
        }
        ++out.strength_groups;
    }
    const double dof = static_cast<double>(x.size()) - out.strength_groups;
    if (dof > 0) out.strength_sd_1 = std::sqrt(ss1 / dof), out.strength_sd_4 = std::sqrt(ss4 / dof);
    try {
        out.strength_correlation = analysis::pearson(x, y);
    } catch (const analysis::FitError& e) {
        out.why_not_strength = x.empty() ? "no slice reaches γ = 4 % in a group of three or more"
                                         : std::string(e.what());
    }
    out.dilation_rate = estimate_of(rate);
    try {
        out.dilation_vs_p = analysis::fit_line(ratio_p, rate);
        out.dilation_vs_pp = analysis::fit_line(ratio_pp, rate);
    } catch (const analysis::FitError& e) {
        out.why_not_dilation = e.what();
    }
}
}  // namespace

SeriesIIILocal measure_series_iii_local(const std::vector<PayloadData>& runs,
                                        const std::vector<double>& edges_p) {
    SeriesIIILocal out;
    out.runs = static_cast<int>(runs.size());
    rotations(runs, out);
    strengths_and_dilatancy(runs, edges_p, out);
    return out;
}

}  // namespace demlab::reproduce
