#include "reproduce/campaign_analysis.hpp"

#include <algorithm>
#include <cmath>

#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

namespace {
using nlohmann::json;

json number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json estimate(const Estimate& e) {
    return {{"mean", number(e.mean)}, {"se", number(e.standard_error)}, {"n", e.n}};
}

json line(const std::optional<analysis::LineFit>& f) {
    if (!f) return nullptr;
    return {{"intercept", f->a},        {"slope", f->b}, {"se_intercept", f->se_a},
            {"se_slope", f->se_b},      {"n", f->n},     {"t_critical", f->t_critical},
            {"r_squared", f->r_squared}};
}

json curve(const analysis::AveragedCurve& c) {
    json g = json::array(), m = json::array(), se = json::array(), n = json::array();
    for (std::size_t i = 0; i < c.gamma.size(); ++i)
        if (c.count[i] > 0)
            g.push_back(c.gamma[i]), m.push_back(c.mean[i]), se.push_back(c.standard_error[i]),
                n.push_back(c.count[i]);
    return {{"gamma", g}, {"sigma21_mean", m}, {"sigma21_se", se}, {"count", n}};
}

json why(const std::string& s) { return s.empty() ? json(nullptr) : json(s); }

double smallest_gamma_max(const std::vector<PayloadData>& runs) {
    double g = INFINITY;
    for (const auto& r : runs)
        g = std::min(g, r.spec["loading"].value("gamma_max", static_cast<double>(INFINITY)));
    return std::isfinite(g) ? g : 0.0;
}

json series_ii(const SeriesII& ii) {
    json slopes = json::array();
    for (const auto& x : ii.slope_at_gamma_o)
        slopes.push_back({{"gamma_o", x.gamma_o}, {"slope", estimate(x.slope)}});
    return {{"runs", ii.runs},
            {"sigma21", curve(ii.sigma21)},
            {"peak_sigma21", estimate(ii.peak_sigma21)},
            {"gamma_at_peak", estimate(ii.gamma_at_peak)},
            {"max_dilation_rate", estimate(ii.max_dilation_rate)},
            {"slope_at_gamma_o", slopes},
            {"slope_half_width", k_stage_slope_half_width}};
}

json series_iii(const SeriesIII& iii, const SeriesIIILocal& l) {
    json bins = json::array();
    for (const auto& b : iii.bins) {
        json c = curve(b);
        c["ratio_pp"] = {b.ratio_pp_lo, b.ratio_pp_hi};
        c["ratio_p"] = {b.ratio_p_lo, b.ratio_p_hi};
        c["samples"] = b.samples;
        bins.push_back(std::move(c));
    }
    json corr = nullptr;
    if (l.strength_correlation)
        corr = {{"r", l.strength_correlation->r},
                {"interval_95", {l.strength_correlation->lo, l.strength_correlation->hi}},
                {"n", l.strength_correlation->n},
                {"groups", l.strength_groups},
                {"sd_at_1", l.strength_sd_1},
                {"sd_at_4", l.strength_sd_4}};
    return {{"runs", iii.runs},
            {"samples", iii.samples},
            {"skipped_unstrained", iii.skipped},
            {"bins", bins},
            {"hardening", line(iii.hardening)},
            {"gamma_ref", iii.gamma_ref},
            {"why_not", why(iii.why_not)},
            {"rotation_ratio", estimate(l.rotation_ratio)},
            {"spin_spread_ratio", estimate(l.spin_ratio)},
            {"spin_spread_ratio_robust", estimate(l.spin_ratio_robust)},
            {"why_not_rotation", why(l.why_not_rotation)},
            {"strength_correlation_1_4", corr},
            {"why_not_strength", why(l.why_not_strength)},
            {"dilation_rate", estimate(l.dilation_rate)},
            {"dilation_rate_vs_ratio_p", line(l.dilation_vs_p)},
            {"dilation_rate_vs_ratio_pp", line(l.dilation_vs_pp)},
            {"why_not_dilation", why(l.why_not_dilation)}};
}

json series_i(const SeriesI& i) {
    return {{"runs", i.runs},
            {"microband_spacing", estimate(i.microband_spacing)},
            {"microband_thickness", estimate(i.microband_thickness)},
            {"void_area_fraction_above_2", estimate(i.fraction_above_2)},
            {"void_area_fraction_above_3", estimate(i.fraction_above_3)},
            {"why_not_microbands", why(i.why_not_microbands)},
            {"band_thickness", estimate(i.band_thickness)},
            {"band_persistent_since", estimate(i.persistent_since)},
            {"why_not_band", why(i.why_not_band)}};
}

json series_iv(const SeriesIV& iv) {
    json rows = json::array();
    for (const auto& r : iv.rows)
        rows.push_back({{"gamma_o", r.gamma_o},
                        {"G_plus", estimate(r.G_plus)},
                        {"G_minus", estimate(r.G_minus)},
                        {"B1_zero", estimate(r.B1_zero)},
                        {"B1_plus04", estimate(r.B1_plus)},
                        {"B1_minus04", estimate(r.B1_minus)},
                        {"B2_plus", estimate(r.B2_plus)},
                        {"B2_minus", estimate(r.B2_minus)},
                        {"holds_subtracted", r.holds_subtracted},
                        {"without_hold", r.without_hold},
                        {"read_as_measured", r.read_as_measured}});
    return {{"increments", iv.increments},
            {"holds", iv.holds},
            {"rows", rows},
            {"why_not", why(iv.why_not)}};
}
}  // namespace

json analyse_payloads(const std::vector<NamedPayload>& payloads) {
    std::vector<PayloadData> ii, iii, iv;
    std::vector<std::filesystem::path> series_i_files;
    double gamma_max_i = INFINITY;
    json skipped = json::array();
    for (const auto& p : payloads) {
        try {
            PayloadData d = read_payload(p.file);
            const std::string series = d.spec.value("series", "");
            if (series == "I") {  // measure_series_i reads void cells and profiles itself
                series_i_files.push_back(p.file);
                gamma_max_i = std::min(gamma_max_i, d.spec["loading"].value("gamma_max", 0.0));
            } else if (series == "II")
                ii.push_back(std::move(d));
            else if (series == "III")
                iii.push_back(std::move(d));
            else if (series == "IV")
                iv.push_back(std::move(d));
            else
                skipped.push_back(
                    {{"name", p.name}, {"reason", "'" + series + "' is no series of the paper"}});
        } catch (const std::exception& e) {
            // The reason names the file by the caller's name only (no server paths).
            std::string what = e.what();
            const std::string path = p.file.string();
            for (std::size_t at = path.empty() ? std::string::npos : what.find(path);
                 at != std::string::npos; at = what.find(path, at + p.name.size()))
                what.replace(at, path.size(), p.name);
            skipped.push_back({{"name", p.name}, {"reason", what}});
        }
    }
    ScaleSettings s;
    s.gamma_max_ii = smallest_gamma_max(ii);
    s.gamma_max_iii = smallest_gamma_max(iii);
    s.gamma_max_i = std::isfinite(gamma_max_i) ? gamma_max_i : 0.0;
    json out = {
        {"payloads", payloads.size()},
        {"analysed",
         {{"I", series_i_files.size()}, {"II", ii.size()}, {"III", iii.size()}, {"IV", iv.size()}}},
        {"skipped", skipped},
        {"units", "stresses and moduli in p0, lengths in D50"}};
    if (!series_i_files.empty()) out["series_i"] = series_i(measure_series_i(series_i_files, s));
    // Series II's slope at the γo of the Series IV increments given (G^ep,+ should follow it).
    const SeriesIV increments = measure_series_iv(iv);
    for (const auto& r : increments.rows) s.gamma_o.push_back(r.gamma_o);
    SeriesII reference;
    if (!ii.empty()) {
        reference = measure_series_ii(ii, s);
        out["series_ii"] = series_ii(reference);
    }
    if (!iii.empty()) {
        const SeriesIII m = measure_series_iii(iii, reference, s);
        out["series_iii"] = series_iii(m, measure_series_iii_local(iii, m.edges_p));
    }
    if (!iv.empty()) out["series_iv"] = series_iv(increments);
    return out;
}

}  // namespace demlab::reproduce
