// The moduli rows: §5.3.1's small-strain G0 and B2, and Series IV's Table 2.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "reproduce/claim_rows.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce::detail {

namespace {
/// The G' window of the second (G0, B2) row: about where Series II's chord meets the paper's 183.
constexpr double k_paper_like_window = 1.5e-3;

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
}  // namespace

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

}  // namespace demlab::reproduce::detail
