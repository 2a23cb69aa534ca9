#include "reproduce/claims.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "analysis/student_t.hpp"
#include "reproduce/claim_rows.hpp"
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
// Every row from one set of measurements (the pooled runs, or one packing's), not yet judged.
std::vector<Claim> claims_of(const Measurements& m, const ScaleSettings& s) {
    std::vector<Claim> out;
    detail::add_small_strain_claims(m, s, out);
    detail::add_series_iv_claims(m, s, out);
    detail::add_series_ii_iii_claims(m, s, out);
    detail::add_series_i_claims(m, s, out);
    detail::add_series_iii_local_claims(m, s, out);
    detail::add_band_model_claims(m, s, out);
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
