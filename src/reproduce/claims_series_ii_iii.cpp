// The rows of Series II and III: the uniform and sinusoidal curves, and the local responses.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "reproduce/claim_rows.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce::detail {

// Series II and III: the uniform and sinusoidal curves, strengths and dilatancy.
void add_series_ii_iii_claims(const Measurements& m, const ScaleSettings& s,
                              std::vector<Claim>& out) {
    const auto& ii = m.series_ii;
    const std::string runs = std::to_string(ii.runs) + " Series II runs (seeds)";
    out.push_back(from_estimate("largest dilation rate dεv/dγ, Series II", "§5.4",
                                "as large as 0.30", 0.30, 0.30, ii.max_dilation_rate, runs));
    {
        Claim p = from_estimate("strain at the peak of σ21, Series II (G^ep,+ < 0 beyond)",
                                "§5.3.2", "slope slightly negative beyond γ ≈ 2.7 %", 0.027, 0.027,
                                ii.gamma_at_peak, runs);
        if (p.measured && p.value > 0.95 * s.gamma_max_ii) {
            p.measured = false;
            char buf[96];
            std::snprintf(buf, sizeof buf, "σ21 still rising at the end of the run (γ = %.3g)",
                          s.gamma_max_ii);
            p.note = buf;
        }
        out.push_back(p);
    }
    {
        Claim p = from_estimate("peak σ21/p0 of the constrained (Series II) test",
                                "§4.2, Fig. compare_con_uncon", "figure only", -inf, inf,
                                ii.peak_sigma21, runs);
        if (p.measured && ii.gamma_at_peak.mean > 0.95 * s.gamma_max_ii)
            p.note = "the run ends before the peak: this is σ21 at its end";
        out.push_back(p);
    }
    {
        Claim part = from_estimate(
            "strain where the constrained and unconstrained stresses begin to differ (Series II "
            "− I > 0.01)",
            "§4.2, Fig. compare_con_uncon", "about 0.4 %", 0.004, 0.004, m.i_vs_ii.stresses_part_at,
            "mean curves of the Series I and II runs");
        Claim apart = from_estimate(
            "strain from which the constrained and unconstrained stresses stay apart (Series II "
            "− I > 0.01)",
            "§4.2, Fig. compare_con_uncon", "abrupt divergence at 2.1 %", 0.021, 0.021,
            m.i_vs_ii.stresses_diverge_from, "mean curves of the Series I and II runs");
        part.note = apart.note = m.i_vs_ii.why_not;
        if (part.note.empty())
            part.note = "the first γ where Series II's σ21 exceeds Series I's by more than 0.01 p0";
        if (apart.note.empty())
            apart.note =
                "the smallest γ from which Series II's σ21 stays above Series I's by "
                "more than 0.01 p0";
        out.push_back(part), out.push_back(apart);
    }
    {
        Claim steep = from_estimate(
            "σ21 at |γ'D50/γ| ≥ 0.4 less Series II's, at fixed γ, Series III (p0)", "§5.2",
            "γ'' hardening entirely counteracted: ≤ 0", -inf, 0.0,
            m.series_iii.steep_gradient_excess, "shapes with a bin at |γ'D50/γ| ≥ 0.4");
        if (steep.measured) {
            char buf[64];
            std::snprintf(buf, sizeof buf, "at γ = %.3g", m.series_iii.gamma_steep);
            steep.note = buf;
        }
        out.push_back(steep);
        const auto& iii = m.series_iii;
        char shape[160];
        std::snprintf(shape, sizeof shape,
                      "n = %d, %d bins of |γ'D50/γ| (0.1 wide to 0.5, then 0.5–0.7–1–1.5), each "
                      "read as far as all its slices reach",
                      iii.loop_n, iii.loop_bins);
        Claim low = from_estimate(
            "lowest σ21/p0 level whose contour closes into a loop in the γ–|γ'| plane, Series III",
            "§5.2, Fig. Gammap_3", "looped contours for about 0.55–0.62", 0.55, 0.55,
            iii.loop_level_low, shape);
        Claim high = from_estimate(
            "highest σ21/p0 level whose contour closes into a loop in the γ–|γ'| plane, Series "
            "III",
            "§5.2, Fig. Gammap_3", "looped contours for about 0.55–0.62", 0.62, 0.62,
            iii.loop_level_high, shape);
        // Half the width of the paper's range of looped levels.
        low.relevant = high.relevant = 0.035;
        low.note = high.note =
            iii.why_not_loops.empty()
                ? "above the steepest path's peak and every path's end; below the highest peak"
                : iii.why_not_loops;
        out.push_back(low), out.push_back(high);
    }
    {
        Claim h = make_claim("dσ21/d(γ''D50²/γ) at fixed γ, Series III with γ' ≈ 0 (p0)",
                             "§5.1, Fig. Gammapp", "negative γ'' hardens: slope < 0", -inf, 0.0);
        const auto& iii = m.series_iii;
        if (iii.hardening) {
            h.measured = true;
            h.value = iii.hardening->b, h.standard_error = iii.hardening->se_b;
            h.t_critical = iii.hardening->t_critical, h.samples = iii.hardening->n;
            char buf[96];
            std::snprintf(buf, sizeof buf, "%d shapes at γ = %.3g", iii.hardening->n,
                          iii.gamma_ref);
            h.samples_text = buf;
        } else {
            h.note = iii.why_not;
        }
        out.push_back(h);
    }
}
// Series III: the local responses (rotations, spins, strengths).
void add_series_iii_local_claims(const Measurements& m, const ScaleSettings& /*s*/,
                                 std::vector<Claim>& out) {
    {
        // Series III's local responses (§5.4–§5.6, measure_series_iii_local.cpp).
        const SeriesIIILocal& l = m.series_iii_local;
        const std::string per_run = std::to_string(l.rotation_ratio.n) + " Series III runs";
        Claim rot = from_estimate(
            "mean particle rotation / mean-field rotation −γ/2, Series III slices at the largest "
            "n, rattlers excluded",
            "abstract, §5.5", "nearly equal (ratio 1)", 1.0, 1.0, l.rotation_ratio,
            per_run + "; per run, least squares over its slices at 0.99 γmax");
        const std::string spins =
            std::to_string(l.spin_ratio.n) +
            " Series III runs of the largest n; rotation increments between 0.96 and 0.99 γmax "
            "of the particles with 2 or more contacts at both, per run the median over its "
            "strongly strained slices";
        Claim spin = from_estimate(
            "standard deviation of particle spins / mean-field spin, Series III, rattlers "
            "excluded",
            "§5.5", "about 12", 12.0, 12.0, l.spin_ratio, spins);
        Claim robust = from_estimate(
            "robust spread (1.4826 × MAD) of particle spins / mean-field spin, Series III", "§5.5",
            "about 12 (as a standard deviation)", 12.0, 12.0, l.spin_ratio_robust, spins);
        rot.note = spin.note = robust.note = l.why_not_rotation;
        if (rot.note.empty())
            rot.note =
                "rattlers (fewer than 2 contacts, counted from the snapshot's overlaps) are left "
                "out: one spins freely and moves the mean of a ~30-particle slice by more than "
                "the mean-field rotation";
        if (spin.note.empty())
            spin.note = "heavy-tailed even without rattlers (see the robust spread)";
        out.push_back(rot), out.push_back(spin), out.push_back(robust);
        const std::string groups = std::to_string(l.strengths.size()) +
                                   " slices reaching γ = 4 %, as deviations from the means of " +
                                   std::to_string(l.strength_groups) + " groups (n, |γ'/γ| bin)";
        // The paper's r is itself a sample of 96: its own 95 % interval (Fisher's z) is the
        // range a reproduction can be asked to meet.
        const double z = std::atanh(0.54), half = 1.959963984540054 / std::sqrt(96.0 - 3.0);
        char paper_r[96];
        std::snprintf(paper_r, sizeof paper_r, "0.54 (96 samples; its 95 %% interval [%.2f, %.2f])",
                      std::tanh(z - half), std::tanh(z + half));
        Claim corr = make_claim("correlation of local strengths σ21 at γ = 1 % and 4 %, Series III",
                                "§5.6, Fig. scatter_shear", paper_r, std::tanh(z - half),
                                std::tanh(z + half));
        Claim spread = make_claim(
            "spread of local strengths at 4 % / at 1 % (sd about the group means), Series III",
            "§5.6", "the range grows with strain: > 1", 1.0, inf);
        if (l.strength_correlation) {
            const auto& r = *l.strength_correlation;
            corr.measured = spread.measured = true;
            corr.value = r.r, corr.standard_error = r.standard_error();
            corr.t_critical = spread.t_critical = 1.959963984540054;  // Fisher z: normal
            corr.samples = spread.samples = r.n;
            corr.samples_text = spread.samples_text = groups;
            corr.note = "95 % interval from Fisher's z: [" + std::to_string(r.lo).substr(0, 5) +
                        ", " + std::to_string(r.hi).substr(0, 5) + "]";
            spread.value = l.strength_sd_4 / l.strength_sd_1;
            // ln of a ratio of two correlated spreads: variance (1 − r²)/dof.
            const double dof = std::max(1, r.n - l.strength_groups);
            spread.standard_error = spread.value * std::sqrt((1.0 - r.r * r.r) / dof);
        } else {
            corr.note = spread.note = l.why_not_strength;
        }
        out.push_back(corr), out.push_back(spread);

        for (const auto& [fit, what] : {std::pair{&l.dilation_vs_p, "|γ'D50/γ|"},
                                        std::pair{&l.dilation_vs_pp, "γ''D50²/γ"}}) {
            Claim d = make_claim(std::string("slope of the local dilation rate dεv/dγ against ") +
                                     what + ", Series III",
                                 "abstract, §5.4", "minimal dependence (slope ≈ 0)", 0.0, 0.0);
            if (*fit) {
                const auto& f = **fit;
                d.measured = true;
                d.value = f.b, d.standard_error = f.se_b, d.t_critical = f.t_critical;
                d.samples = f.n;
                d.samples_text = std::to_string(f.n) + " folded slices";
                char buf[96];
                std::snprintf(buf, sizeof buf, "mean dilation rate %.3g ± %.2g",
                              l.dilation_rate.mean, l.dilation_rate.standard_error);
                d.note = buf;
            } else {
                d.note = l.why_not_dilation;
            }
            out.push_back(d);
        }
    }
}

}  // namespace demlab::reproduce::detail
