#include "analysis/incremental_moduli.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {

namespace {
Estimate estimate(const std::vector<double>& v) {
    Estimate e;
    e.n = static_cast<int>(v.size());
    if (v.empty()) {
        e.mean = std::numeric_limits<double>::quiet_NaN();
        return e;
    }
    for (double x : v) e.mean += x / static_cast<double>(v.size());
    if (v.size() > 1) {
        double ss = 0.0;
        for (double x : v) ss += (x - e.mean) * (x - e.mean);
        e.standard_error =
            std::sqrt(ss / static_cast<double>(v.size() - 1) / static_cast<double>(v.size()));
    }
    return e;
}

std::string where(std::size_t k, const char* field) {
    return "samples[" + std::to_string(k) + "]." + field;
}

double divisor(double v, std::size_t k, const char* field) {
    if (v == 0.0)
        throw FitError(where(k, field) + ": is zero, but this condition's modulus divides by it");
    return v;
}

double loading_direction(const IncrementSample& s) { return s.gamma_o < 0.0 ? -1.0 : 1.0; }

// B1 of conditions 4 and 5: the G^ep part removed with the row's mean G, whose uncertainty adds
// to the scatter of the samples (first order). |dγ'| has no sign, so B1 is taken in the stage's
// direction (a mirrored campaign, γo < 0, gives the same B1).
Estimate separate_b1(const std::vector<const IncrementSample*>& s, const Estimate& G) {
    if (s.empty() || G.n == 0)
        return estimate({});  // without G^ep± the B1 part cannot be separated
    std::vector<double> b1;
    double lever = 0.0;  // mean dγ/|dγ'| in the stage's direction
    for (const auto* p : s) {
        const double dir = loading_direction(*p);
        b1.push_back(dir * (p->dsigma21 - G.mean * p->dgamma) / p->dgamma_p);
        lever += dir * p->dgamma / p->dgamma_p / static_cast<double>(s.size());
    }
    Estimate e = estimate(b1);
    e.standard_error = std::hypot(e.standard_error, lever * G.standard_error);
    return e;
}

bool same_level(double a, double b) {
    return std::abs(a - b) <= 1e-9 * std::max(std::abs(a), std::abs(b));
}

bool is_control(const IncrementSample& s) { return s.hold || s.uniform_control; }

// B1 of conditions 4 and 5 against their uniform controls (same seed, γo and condition): the
// control carries the increment's dγ at the same amplitude, rate and reading levels, so its dσ21
// is the G^ep dγ part whatever its strain dependence. Increments without a control are left out.
Estimate b1_against_controls(const std::vector<const IncrementSample*>& s,
                             std::span<const IncrementSample> all) {
    std::vector<double> b1;
    for (const auto* p : s) {
        const auto control = std::find_if(all.begin(), all.end(), [&](const auto& c) {
            return c.uniform_control && c.seed == p->seed && c.condition == p->condition &&
                   same_level(c.gamma_o, p->gamma_o);
        });
        if (control == all.end()) continue;
        b1.push_back(loading_direction(*p) * (p->dsigma21 - control->dsigma21) / p->dgamma_p);
    }
    return estimate(b1);
}

// How an increment was read: less its hold, without the hold it needs, or as measured.
enum class Reading { hold_subtracted, without_hold, as_measured };

// The increments, each less the relaxation of its hold (same seed, γo and condition) where its
// reading levels stop straining.
std::vector<IncrementSample> relative_to_holds(std::span<const IncrementSample> samples,
                                               std::vector<Reading>& readings) {
    std::vector<IncrementSample> out;
    for (const auto& s : samples) {
        if (is_control(s)) continue;
        out.push_back(s);
        if (!needs_hold(s)) {
            readings.push_back(Reading::as_measured);
            continue;
        }
        const auto hold = std::find_if(samples.begin(), samples.end(), [&](const auto& h) {
            return h.hold && h.seed == s.seed && h.condition == s.condition &&
                   same_level(h.gamma_o, s.gamma_o);
        });
        if (hold == samples.end()) {
            readings.push_back(Reading::without_hold);
        } else {
            out.back().dsigma21 -= hold->dsigma21;
            readings.push_back(Reading::hold_subtracted);
        }
    }
    return out;
}
}  // namespace

bool needs_hold(const IncrementSample& s) { return s.dgamma == 0.0; }

std::vector<Table2Row> incremental_moduli(std::span<const IncrementSample> all) {
    for (std::size_t k = 0; k < all.size(); ++k) {
        const auto& s = all[k];
        if (s.condition < 1 || s.condition > 5)
            throw FitError(where(k, "condition") + ": must be 1..5");
        for (auto [v, f] : {std::pair{s.gamma_o, "gamma_o"},
                            {s.dgamma, "dgamma"},
                            {s.dgamma_p, "dgamma_p"},
                            {s.dgamma_pp, "dgamma_pp"},
                            {s.dsigma21, "dsigma21"}})
            if (!std::isfinite(v)) throw FitError(where(k, f) + ": is not finite");
        if (is_control(s)) continue;  // a control divides by nothing
        if (s.condition == 1) divisor(s.dgamma, k, "dgamma");
        if (s.condition == 2 || s.condition >= 4) divisor(s.dgamma_p, k, "dgamma_p");
        if (s.condition == 3) divisor(s.dgamma_pp, k, "dgamma_pp");
    }
    std::vector<Reading> readings;
    const std::vector<IncrementSample> samples = relative_to_holds(all, readings);
    std::vector<double> levels;
    for (const auto& s : all) {
        const bool known = std::any_of(levels.begin(), levels.end(),
                                       [&](double g) { return same_level(g, s.gamma_o); });
        if (!known) levels.push_back(s.gamma_o);
    }
    std::sort(levels.begin(), levels.end());
    std::vector<Table2Row> rows;
    for (const double g : levels) {
        std::vector<double> g_plus, g_minus, b1_zero, b2_plus, b2_minus;
        std::vector<const IncrementSample*> c4, c5;
        Table2Row r;
        for (std::size_t q = 0; q < samples.size(); ++q) {
            const auto& s = samples[q];
            if (!same_level(s.gamma_o, g)) continue;
            switch (readings[q]) {
                case Reading::hold_subtracted:
                    ++r.holds_subtracted;
                    break;
                case Reading::without_hold:
                    ++r.without_hold;
                    break;
                case Reading::as_measured:
                    ++r.read_as_measured;
                    break;
            }
            // Loading and unloading are judged against the uniform stage's direction (dγ/γo,
            // dγ''/γo).
            const double dir = loading_direction(s);
            switch (s.condition) {
                case 1:
                    (dir * s.dgamma > 0 ? g_plus : g_minus).push_back(s.dsigma21 / s.dgamma);
                    break;
                case 2:
                    b1_zero.push_back(dir * s.dsigma21 / s.dgamma_p);
                    break;
                case 3:
                    (dir * s.dgamma_pp > 0 ? b2_plus : b2_minus)
                        .push_back(s.dsigma21 / s.dgamma_pp);
                    break;
                case 4:
                    c4.push_back(&s);
                    break;
                case 5:
                    c5.push_back(&s);
                    break;
            }
        }
        r.gamma_o = g;
        r.G_plus = estimate(g_plus);
        r.G_minus = estimate(g_minus);
        r.B1_zero = estimate(b1_zero);
        r.B2_plus = estimate(b2_plus);
        r.B2_minus = estimate(b2_minus);
        r.B1_plus = separate_b1(c4, r.G_plus);
        r.B1_minus = separate_b1(c5, r.G_minus);
        r.B1_plus_control = b1_against_controls(c4, all);
        r.B1_minus_control = b1_against_controls(c5, all);
        rows.push_back(r);
    }
    return rows;
}

}  // namespace demlab::analysis
