#include "reproduce/claims.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "analysis/student_t.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

std::string_view to_string(Verdict v) {
    switch (v) {
        case Verdict::agrees:
            return "agrees";
        case Verdict::disagrees:
            return "disagrees";
        case Verdict::inconclusive:
            return "inconclusive";
        case Verdict::not_measured:
            return "not measured at this scale";
        case Verdict::no_paper_value:
            return "no value in the paper's text";
    }
    return "?";
}

namespace {
constexpr double inf = std::numeric_limits<double>::infinity();
/// The G' window of the second (G0, B2) row: about where Series II's chord meets the paper's 183.
constexpr double k_paper_like_window = 1.5e-3;

Claim make_claim(std::string quantity, std::string where, std::string paper, double lo = -inf,
                 double hi = inf) {
    Claim c;
    c.quantity = std::move(quantity), c.where = std::move(where), c.paper_text = std::move(paper);
    c.paper_lo = lo, c.paper_hi = hi;
    return c;
}

void judge(Claim& c) {
    if (!c.measured || !std::isfinite(c.value)) {
        c.measured = false;
        c.verdict = Verdict::not_measured;
        return;
    }
    if (c.samples < 2 || !std::isfinite(c.standard_error)) {
        c.verdict = Verdict::not_measured;
        if (c.note.empty()) c.note = "one sample: no uncertainty";
        return;
    }
    if (c.t_critical <= 0.0) c.t_critical = analysis::student_t_quantile(0.975, c.samples - 1);
    if (!std::isfinite(c.paper_lo) && !std::isfinite(c.paper_hi)) {
        c.verdict = Verdict::no_paper_value;
        return;
    }
    c.detectable = c.t_critical * c.standard_error;
    const double lo = c.value - c.detectable, hi = c.value + c.detectable;
    c.verdict = hi >= c.paper_lo && lo <= c.paper_hi ? Verdict::agrees : Verdict::disagrees;
    // An interval wide enough to take in values that differ from the paper's by more than
    // matters says nothing either way.
    if (c.verdict == Verdict::agrees && std::isfinite(c.relevant) && c.detectable > c.relevant)
        c.verdict = Verdict::inconclusive;
}

// The difference that matters when a row gives none: a fourth of the paper's value, or half the
// width of its range where that is larger (two-sided statements only).
void default_relevance(Claim& c) {
    if (std::isfinite(c.relevant) || !std::isfinite(c.paper_lo) || !std::isfinite(c.paper_hi))
        return;
    const double mid = 0.5 * (c.paper_lo + c.paper_hi);
    const double r = std::max(0.25 * std::abs(mid), 0.5 * (c.paper_hi - c.paper_lo));
    if (r > 0.0) c.relevant = r;
}

Claim from_estimate(std::string quantity, std::string where, std::string paper, double lo,
                    double hi, const Estimate& e, std::string samples_text) {
    Claim c = make_claim(std::move(quantity), std::move(where), std::move(paper), lo, hi);
    c.measured = e.n > 0;
    c.value = e.mean;
    c.standard_error = e.standard_error;
    c.samples = e.n;
    c.samples_text = std::move(samples_text);
    return c;
}

// The paper's Table 2 gives one value over its γo = 0.5–5 %: pool the levels (mean of the per-γo
// means; their errors are independent). With one increment per level (one seed) a level has no
// error of its own, and pooling zeros would claim a certainty nobody measured: the spread of the
// per-γo values about their mean is then the uncertainty (it also holds any dependence on γo, so
// it errs on the wide side).
std::pair<Estimate, std::string> pooled_over_levels(const std::vector<Estimate>& per_level) {
    double var = 0.0;
    int samples = 0;
    bool every_level_has_an_error = true;
    std::vector<double> means;
    for (const Estimate& e : per_level) {
        if (e.n == 0 || !std::isfinite(e.mean)) continue;
        var += e.standard_error * e.standard_error, samples += e.n;
        means.push_back(e.mean);
        every_level_has_an_error =
            every_level_has_an_error && e.n >= 2 && std::isfinite(e.standard_error);
    }
    const int levels = static_cast<int>(means.size());
    Estimate pooled = estimate_of(means);  // the mean of the per-γo means; s.e. from their spread
    std::string text =
        std::to_string(samples) + " increments over " + std::to_string(levels) + " γo";
    if (every_level_has_an_error) {
        pooled.n = samples;
        pooled.standard_error = levels ? std::sqrt(var) / levels : 0.0;
    } else {
        text += "; one increment per γo: s.e. from the spread over γo";
    }
    return {pooled, text};
}

Claim table2(const char* quantity, const char* paper, double v,
             const std::vector<analysis::Table2Row>& rows,
             analysis::Estimate analysis::Table2Row::*field) {
    std::vector<Estimate> per_level;
    for (const auto& r : rows) per_level.push_back(r.*field);
    auto [pooled, text] = pooled_over_levels(per_level);
    return from_estimate(quantity, "Table 2", paper, v, v, pooled, std::move(text));
}

// §5.3.2: "G^ep,+ is simply the slope of the stress-strain curve". Per γo, Series IV's
// condition 1+ less Series II's slope there (independent runs: the errors add in quadrature; the
// sample count is the increments').
Claim loading_modulus_against_curve(const SeriesIV& iv, const SeriesII& ii) {
    std::vector<Estimate> per_level;
    for (const auto& r : iv.rows) {
        const Estimate* slope = stage_slope_at(ii, r.gamma_o);
        if (!slope || slope->n == 0 || r.G_plus.n == 0) continue;
        Estimate d = r.G_plus;
        d.mean -= slope->mean;
        d.standard_error = std::hypot(r.G_plus.standard_error, slope->standard_error);
        if (slope->n < 2) d.n = std::min(d.n, 1);  // a slope without error gives none here
        per_level.push_back(d);
    }
    auto [pooled, text] = pooled_over_levels(per_level);
    char window[64];
    std::snprintf(window, sizeof window, "; Series II fitted over γo ± %.2g",
                  k_stage_slope_half_width);
    return from_estimate("G^ep,+ (Series IV, condition 1+) − slope of Series II's σ21 at γo (p0)",
                         "§5.3.2", "G^ep,+ is the curve's slope: 0", 0.0, 0.0, pooled,
                         text + window);
}

// The G0 and B2 rows from a fit G' = G0 + B2 γ''/γ, with the fit's own errors and t.
void from_moduli_fit(const analysis::SmallStrainModuli& f, const std::string& samples, Claim& g,
                     Claim& b) {
    g.measured = b.measured = true;
    g.value = f.G0(), g.standard_error = f.fit.se_a;
    b.value = f.B2(), b.standard_error = f.fit.se_b;
    g.t_critical = b.t_critical = f.fit.t_critical;
    g.samples = b.samples = f.fit.n;
    g.samples_text = b.samples_text = samples;
}

// §5.3.1: the small-strain modulus G0 and the gradient modulus B2.
void add_small_strain_claims(const Measurements& m, const ScaleSettings& s,
                             std::vector<Claim>& out) {
    const auto& ss = m.small_strain;
    const std::string fit_samples =
        ss.fit ? std::to_string(ss.fit->fit.n) + " shapes (n = 0 Series II" + ", n ≥ 1 Series III)"
               : "";
    {
        Claim g = make_claim("G0, small-strain shear modulus (p0)", "§5.3.1, Eq. G_gammapp",
                             "about 183 p0", 183, 183);
        Claim b = make_claim("B2, small-strain second-gradient modulus (D50² p0)",
                             "§5.3.1, Eq. G_gammapp", "50–80 D50² p0", 50, 80);
        Claim l =
            make_claim("microband spacing λ = 2π√(B2/G0) (D50)", "§6.1", "3.3–4.2 D50", 3.3, 4.2);
        if (ss.fit) {
            from_moduli_fit(*ss.fit, fit_samples, g, b);
        } else {
            g.note = b.note = ss.why_not;
        }
        if (ss.spacing) {
            l.measured = true;
            l.value = ss.spacing->lambda, l.standard_error = ss.spacing->se_lambda;
            l.t_critical = ss.fit->fit.t_critical, l.samples = ss.fit->fit.n;
            l.samples_text = fit_samples;
        } else {
            l.note = ss.why_not.empty() ? "no fit" : ss.why_not;
        }
        out.push_back(g), out.push_back(b), out.push_back(l);
    }
    {
        // The paper gives no window for G'; over 0–0.15 % our Series II chord is near its 183.
        const auto w =
            std::find_if(ss.window_fits.begin(), ss.window_fits.end(), [&](const WindowFit& f) {
                return std::abs(f.strain - k_paper_like_window) < 1e-9 * k_paper_like_window;
            });
        Claim g = make_claim("G0 with G' over 0 ≤ γ ≤ 0.15 % (p0)", "§5.3.1, Eq. G_gammapp",
                             "about 183 p0 (no window given)", 183, 183);
        Claim b = make_claim("B2 with G' over 0 ≤ γ ≤ 0.15 % (D50² p0)", "§5.3.1, Eq. G_gammapp",
                             "50–80 D50² p0 (no window given)", 50, 80);
        if (w != ss.window_fits.end() && w->fit) {
            from_moduli_fit(*w->fit, std::to_string(w->fit->fit.n) + " shapes, G' over the window",
                            g, b);
        } else {
            g.note = b.note = "the moduli runs do not reach γ = 0.15 %";
        }
        out.push_back(g), out.push_back(b);
        // The γ'' range of the campaign: −(2π n_max/l2)² D50² at the largest shape. The paper's
        // cell is about 134 D50 high; its n = 8 reaches −0.140.
        Claim range = make_claim("most negative γ''D50²/γ explored (the largest n), Series III",
                                 "§4.2, Fig. Gammapp", "0 to −0.140 (n = 8)", -0.140, -0.140);
        range.relevant = 0.005;
        if (!ss.points.empty() && ss.points.back().n > 0) {
            range.measured = true;
            range.value = ss.points.back().ratio_pp;
            range.samples = 2;  // the ratio is set by the cell height: no sampling error
            range.samples_text = "the largest shape's γ' = 0 slices (set by the cell height)";
        }
        out.push_back(range);
        char what[128];
        std::snprintf(
            what, sizeof what,
            "shapes with slices at %.1f ≤ |γ'D50/γ| < %.1f and at γ' ≈ 0, G' over 0–%.2g %%",
            k_zero_first_gradient, k_moderate_first_gradient, 100 * s.small_strain_limit);
        Claim first = from_estimate(
            "G' at 0.1 ≤ |γ'D50/γ| < 0.4 over G' at γ' ≈ 0, less 1, same shape, Series III",
            "§5.3.1",
            "γ' had no discernible effect on the initial stiffness (read: within ±2 %, half the "
            "γ'' effect it did discern)",
            -0.02, 0.02, ss.first_gradient_effect,
            std::to_string(ss.first_gradient_shapes) + " " + what);
        // "No discernible effect" is not "none": what the paper did discern at small strain is
        // B2 γ''/γ at n = 8, 50–80 × 0.14 / 183 = 4–6 % of G0; half of that it would have seen.
        first.note = ss.why_not_first_gradient;
        out.push_back(first);
    }
}

// Series IV: Table 2 of the incremental moduli.
void add_series_iv_claims(const Measurements& m, const ScaleSettings& /*s*/,
                          std::vector<Claim>& out) {
    const auto& t = m.series_iv.rows;
    const std::size_t first_table2_row = out.size();
    out.push_back(
        table2("B1 at dγ = 0 (D50 p0)", "−14 D50 p0", -14, t, &analysis::Table2Row::B1_zero));
    // B1 at ±0.4 against the uniform controls (the conditions' own dγ alone, same amplitude,
    // rate and duration), then by the rule that subtracts condition 1's G^ep± dγ (measured over
    // twice the reading levels' dγ): the difference is the amplitude dependence of G^ep.
    out.push_back(table2("B1 at |dγ'|D50/dγ = +0.4, against its uniform control (D50 p0)",
                         "−3 D50 p0", -3, t, &analysis::Table2Row::B1_plus_control));
    out.push_back(table2("B1 at |dγ'|D50/dγ = −0.4, against its uniform control (D50 p0)",
                         "−11 D50 p0", -11, t, &analysis::Table2Row::B1_minus_control));
    out.push_back(table2("B1 at |dγ'|D50/dγ = +0.4, less condition 1's G^ep,+ dγ (D50 p0)",
                         "−3 D50 p0", -3, t, &analysis::Table2Row::B1_plus));
    out.push_back(table2("B1 at |dγ'|D50/dγ = −0.4, less condition 1's G^ep,− dγ (D50 p0)",
                         "−11 D50 p0", -11, t, &analysis::Table2Row::B1_minus));
    // Table 2's B1 values differ by 3–11 D50 p0 between the ratios: half of that matters.
    for (std::size_t i = first_table2_row; i < out.size(); ++i) out[i].relevant = 5.5;
    out.push_back(table2("B2^ep,+ (dγ''/γo > 0) (D50² p0)", "−100 D50² p0", -100, t,
                         &analysis::Table2Row::B2_plus));
    out.push_back(table2("B2^ep,− (dγ''/γo < 0) (D50² p0)", "−16 D50² p0", -16, t,
                         &analysis::Table2Row::B2_minus));
    // B2^ep,+ on either side of Series II's peak: past it the loading modulus is negative and the
    // levels there pulled the pooled value (at full scale −100.5 over γo ≤ 2 %, −43 over all).
    const double peak = m.series_ii.gamma_at_peak.mean;
    for (const bool before : {true, false}) {
        std::vector<analysis::Table2Row> side;
        for (const auto& r : t)
            if (std::isfinite(peak) && (r.gamma_o < peak) == before) side.push_back(r);
        Claim c = table2(before ? "B2^ep,+ at γo before Series II's peak strain (D50² p0)"
                                : "B2^ep,+ at γo past Series II's peak strain (D50² p0)",
                         "−100 D50² p0", -100, side, &analysis::Table2Row::B2_plus);
        char buf[96];
        std::snprintf(buf, sizeof buf, "; peak at γ = %.3g (Series II mean)", peak);
        c.samples_text += buf;
        if (!std::isfinite(peak)) c.note = "no Series II peak";
        out.push_back(c);
    }
    out.push_back(loading_modulus_against_curve(m.series_iv, m.series_ii));
    {
        // §6.2: "the loading modulus of −1.0 p0 that was measured at strains greater than 4 %"
        // (Fig. G_load_unload b, condition 1+).
        std::vector<analysis::Table2Row> late;
        for (const auto& r : t)
            if (r.gamma_o >= 0.04 - 1e-12) late.push_back(r);
        out.push_back(table2("G^ep,+ at γo ≥ 4 % (Series IV, condition 1+) (p0)", "−1.0 p0", -1.0,
                             late, &analysis::Table2Row::G_plus));
        out.back().where = "§6.2, Fig. G_load_unload";
    }
    if (!m.series_iv.why_not.empty())
        for (std::size_t i = first_table2_row; i < out.size(); ++i)
            out[i].note = m.series_iv.why_not;
}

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

// Series I: microbands and the persistent band.
void add_series_i_claims(const Measurements& m, const ScaleSettings& s, std::vector<Claim>& out) {
    {
        // Series I (§4.1): microbands from the void cells at small strain, and the persistent
        // shear band from the strain profiles (src/analysis/microbands.hpp, shear_bands.hpp).
        const SeriesI& i = m.series_i;
        const std::string per_snapshot = std::to_string(i.microband_spacing.n) +
                                         " void-cell snapshots of " + std::to_string(i.runs) +
                                         " Series I runs";
        Claim sp = from_estimate("microband spacing along x2, Series I void cells (D50)",
                                 "§4.1, Fig. micro_bands", "3.5–8 D50", 3.5, 8.0,
                                 i.microband_spacing, per_snapshot);
        Claim th =
            from_estimate("microband thickness along x2, Series I void cells (D50)",
                          "§4.1, Fig. micro_bands", "1.5–2.5 D50", 1.5, 2.5, i.microband_thickness,
                          std::to_string(i.microband_thickness.n) + " void-cell snapshots of " +
                              std::to_string(i.runs) + " Series I runs");
        Claim normal =
            from_estimate("microband thickness normal to the bands, Series I void cells (D50)",
                          "§4.1, Fig. micro_bands", "1.5–2.5 D50", 1.5, 2.5,
                          i.microband_thickness_normal, per_snapshot);
        char null_text[200];
        std::snprintf(null_text, sizeof null_text,
                      "2D autocorrelation's half-height width normal to its long axis (θ = %.2g° "
                      "to x1); with the shear ratios permuted among the cells (no bands) %.3g",
                      i.microband_theta.mean, i.microband_null_thickness_normal.mean);
        Claim fr = from_estimate("area fraction of void cells shearing > 2× the mean, Series I",
                                 "§4.1, Fig. micro_bands", "shown, not stated", -inf, inf,
                                 i.fraction_above_2, per_snapshot);
        Claim band = from_estimate(
            "persistent shear band thickness in the cumulative γ(x2) at γ̄ = 2.5 %, Series I (D50)",
            "§4.1, Fig. displacements_250", "about 20 D50", 15.0, 25.0, i.band_thickness_cumulative,
            std::to_string(i.band_thickness_cumulative.n) + " of " + std::to_string(i.runs) +
                " Series I runs");
        Claim incremental = from_estimate(
            "persistent shear band thickness in the last window's increment, Series I (D50)",
            "§4.1", "not the paper's statistic", -inf, inf, i.band_thickness,
            std::to_string(i.band_thickness.n) + " of " + std::to_string(i.runs) +
                " Series I runs");
        sp.note = th.note = fr.note = normal.note = i.why_not_microbands;
        if (normal.note.empty()) normal.note = null_text;
        band.note = incremental.note = i.why_not_band;
        if (band.note.empty())
            band.note =
                "full width at half height above the median of γ/γ̄ relative to γ = 0, about the "
                "band active at the end; old bands stay in the profile beside it";
        if (incremental.note.empty())
            incremental.note =
                "full width at half of the peak local/mean increment over the "
                "last window, where the band is at its narrowest";
        const std::string runs_i = std::to_string(i.runs) + " Series I runs";
        Claim first = from_estimate(
            "mean strain of the first shear band (any), Series I", "§4.1, Fig. displacements_250",
            "non-persistent bands from about 0.5 %", 0.005, 0.005, i.first_band_at, runs_i);
        Claim since = from_estimate("mean strain from which the band is persistent, Series I",
                                    "§4.1", "band C persistent from 1.85 %", 0.0185, 0.0185,
                                    i.persistent_since, runs_i);
        char window[128];
        std::snprintf(window, sizeof window,
                      "bands found in windows of %.3g of γ̄, started every %.3g (the resolution)",
                      s.band_window, s.band_step);
        first.note = since.note = i.why_not_band.empty() ? window : i.why_not_band;
        char mean_over[96];
        std::snprintf(mean_over, sizeof mean_over, "; σ21 at each end the mean over ±%.2g of γ̄",
                      k_stress_window);
        Claim drop = from_estimate(
            "change of σ21/p0 over γ̄ = 2.0–2.5 %, Series I (band C becoming persistent)",
            "§6.2.1, Fig. compare_con_uncon", "−0.053 p0", -0.053, -0.053,
            i.softening_paper_interval, runs_i + mean_over);
        Claim drop_own = from_estimate(
            "change of σ21/p0 over the 0.5 % after this run's band became persistent, Series I",
            "§6.2.1", "−0.053 p0 (over band C's 2.0–2.5 %)", -0.053, -0.053,
            i.softening_after_persistent, runs_i + mean_over);
        drop.note = "the paper's interval; our bands become persistent later (row above)";
        drop_own.note = "the same event at the strain where it happens in our runs";
        // §6.2.1's in-band moduli; "matters" is a fourth of the paper's value (from_estimate).
        const std::string in_band =
            " over the 0.5 % after this run's band became persistent, Series I";
        Claim G_band = from_estimate("G^ep,+ inside the band (core: large dγ, dγ″ < 0)" + in_band,
                                     "§6.2.1, Fig. trajectory_200_250b", "≈ −1.2 p0 (band C)", -1.2,
                                     -1.2, i.band_G_plus, runs_i);
        Claim B2_minus_band =
            from_estimate("B2^ep,− inside the band (core)" + in_band + " (D50² p0)",
                          "§6.2.1, Fig. trajectory_200_250b", "≈ −6 D50² p0 (band C)", -6.0, -6.0,
                          i.band_B2_minus, runs_i);
        Claim B2_plus_band = from_estimate(
            "B2^ep,+ inside the band (flanks: smaller dγ, dγ″ > 0)" + in_band + " (D50² p0)",
            "§6.2.1, Fig. trajectory_200_250b", "about −30 D50² p0 (band C)", -30.0, -30.0,
            i.band_B2_plus, runs_i);
        G_band.note = B2_minus_band.note = B2_plus_band.note =
            "slices with dγ > 2× the cell's; on each region's least-squares line dγ″ = a + b dγ, "
            "dσ21 = G dγ + B2 dγ″ (dγ′ ignored, as the paper did) gives B2 = dσ21/a, G = −b B2, "
            "dσ21 the row 'over the 0.5 % after this run's band became persistent'";
        for (Claim* c : {&sp, &th, &normal, &fr, &band, &incremental, &first, &since, &drop,
                         &drop_own, &G_band, &B2_minus_band, &B2_plus_band})
            out.push_back(std::move(*c));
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

// §6.2.2: the 1D band model with this campaign's moduli.
void add_band_model_claims(const Measurements& m, const ScaleSettings& /*s*/,
                           std::vector<Claim>& out) {
    {
        // §6.2.2's 1D band model driven by this campaign's moduli (measure_band_model.cpp).
        const BandModel& b = m.band_model;
        char inputs[256];
        std::snprintf(inputs, sizeof inputs,
                      "G^ep,+ %.3g p0 (Series II at γ = 1.6 %%), G^ep,− %.3g p0, B2^ep,± %.3g / "
                      "%.3g D50² p0, B1 %.3g (dγ = 0), %.3g / %.3g (±0.4) D50 p0",
                      b.G_plus, b.G_minus, b.B2_plus, b.B2_minus, b.B1_zero, b.B1_plus, b.B1_minus);
        Claim core = from_estimate(
            "k² = G^ep,+/B2^ep,− at γ = 1.6 % (1/D50²): > 0 lets a loading band core form without "
            "softening",
            "§6.2.2", "no band while G^ep,+ > 0: k² < 0 (its 3 p0 / −16 D50² p0 = −0.19)", -inf,
            0.0, b.core_k2, "the packing's own moduli");
        Claim weak = from_estimate(
            "1D band model with our moduli and a weak zone G^ep,+ = −1 p0 over 3 D50: peak/mean "
            "dγ",
            "§6.2.2, Fig. profiles_vs_theory a", "a band forms (peak/mean dγ ≥ 2)", 2.0, inf,
            b.weak_zone_peak_to_mean, "the model solved with the packing's own moduli");
        const std::string pooled = std::string("pooled moduli: ") + inputs;
        core.note =
            b.why_not.empty() ? "harmonic core dγ ∝ cos(kx2) where > 0; " + pooled : b.why_not;
        weak.note = b.why_not.empty() ? "from the uniform start; " + pooled : b.why_not;
        out.push_back(core), out.push_back(weak);
    }
}

// Every row from one set of measurements (the pooled runs, or one packing's), not yet judged.
std::vector<Claim> claims_of(const Measurements& m, const ScaleSettings& s) {
    std::vector<Claim> out;
    add_small_strain_claims(m, s, out);
    add_series_iv_claims(m, s, out);
    add_series_ii_iii_claims(m, s, out);
    add_series_i_claims(m, s, out);
    add_series_iii_local_claims(m, s, out);
    add_band_model_claims(m, s, out);
    return out;
}

// The row's value on each packing alone, and the interval over the packings: the packing is the
// unit of replication (shapes, slices, increments and snapshots of one packing are not
// independent). λ is taken from the packings' mean G0 and B2 (a packing's own B2 may be <= 0),
// the correlation through Fisher's z.
void take_over_packings(std::vector<Claim>& rows, const Measurements& m, const ScaleSettings& s) {
    std::vector<std::vector<Claim>> each;
    for (const auto& p : m.per_packing) each.push_back(claims_of(p, s));
    for (std::size_t i = 0; i < rows.size(); ++i) {
        Claim& c = rows[i];
        const bool fisher = c.quantity.starts_with("correlation of local strengths");
        std::vector<double> values;
        std::string per_packing_text;  // what one packing's value rests on
        for (const auto& e : each)
            if (i < e.size() && per_packing_text.empty()) per_packing_text = e[i].samples_text;
        for (const auto& e : each)
            if (i < e.size() && e[i].measured && std::isfinite(e[i].value))
                values.push_back(fisher ? std::atanh(e[i].value) : e[i].value);
        const int packings = static_cast<int>(values.size());
        if (packings < 2) {
            c.measured = false;
            c.note = "measured on fewer than two packings alone";
            continue;
        }
        const Estimate over = estimate_of(values);
        c.measured = true, c.over_packings = true;
        c.value = fisher ? std::tanh(over.mean) : over.mean;
        c.standard_error =
            fisher ? (1.0 - c.value * c.value) * over.standard_error : over.standard_error;
        c.samples = packings;
        c.t_critical = analysis::student_t_quantile(0.975, packings - 1);
        c.samples_text = std::to_string(packings) + " packings; on each: " + per_packing_text;
    }
    const auto find = [&](std::string_view prefix) -> Claim* {
        for (auto& c : rows)
            if (c.quantity.starts_with(prefix)) return &c;
        return nullptr;
    };
    Claim* g0 = find("G0, small-strain");
    Claim* b2 = find("B2, small-strain");
    Claim* lambda = find("microband spacing λ");
    if (!g0 || !b2 || !lambda) return;
    lambda->measured = g0->measured && b2->measured && b2->value > 0.0;
    if (!lambda->measured) {
        lambda->note = "B2 over the packings is not positive";
        return;
    }
    lambda->value = 2 * M_PI * std::sqrt(b2->value / g0->value);
    lambda->standard_error =
        0.5 * lambda->value *
        std::hypot(b2->standard_error / b2->value, g0->standard_error / g0->value);
    lambda->samples = b2->samples, lambda->t_critical = b2->t_critical;
    lambda->samples_text = b2->samples_text + "; λ from the packings' mean G0 and B2";
}
}  // namespace

std::vector<Claim> compare_with_paper(const Measurements& m, const ScaleSettings& s) {
    std::vector<Claim> out = claims_of(m, s);
    if (m.per_packing.size() >= 2) take_over_packings(out, m, s);
    for (auto& c : out) {
        if (!c.over_packings && c.measured && c.note.empty())
            c.note = "one packing: the interval is over samples within it, a lower bound";
        default_relevance(c);
        judge(c);
    }
    return out;
}

}  // namespace demlab::reproduce
