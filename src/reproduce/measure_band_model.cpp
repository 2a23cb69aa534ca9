// §6.2.2, the one-dimensional model of shear bands (analysis/gradient_model.hpp) driven by the
// moduli this campaign measured instead of the paper's: does a band need local softening here
// too? The paper found no band-like solution while G^ep,+ was positive everywhere, and a band
// once a thin zone softened (G^ep,+ = −1 p0 in 3 p0, at γ = 1.6 %, band B's conditions).
// Searching for band-like roots from seeded starts is not a measurement (with one packing's
// moduli a root appeared from one start of seven and vanished when the inputs moved by 1e-6),
// so the uniform case is judged by the sign of the core's k² instead.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "analysis/gradient_model.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {
namespace {

// The paper's band B: a 0.5 % increment after uniform loading to 1.6 %, a weak zone 3 D50 from
// the band's centre (the preset of Fig. profiles_vs_theory a, analysis::band_initiation_params).
constexpr double k_band_strain = 0.016, k_band_increment = 0.005, k_weak_half_width = 3.0;

double mean_over_levels(const std::vector<analysis::Table2Row>& rows,
                        analysis::Estimate analysis::Table2Row::*field) {
    std::vector<double> v;
    for (const auto& r : rows) v.push_back((r.*field).mean);
    return estimate_of(v).mean;  // NaN entries are skipped
}

}  // namespace

BandModel measure_band_model(const SeriesII& ii, const SeriesIV& iv, const ScaleSettings& s) {
    BandModel out;
    const auto& rows = iv.rows;
    if (ii.sigma21.gamma.size() < 3 || rows.empty()) {
        out.why_not = "needs Series II and Series IV runs";
        return out;
    }
    out.G_plus = windowed_slope(ii.sigma21.gamma, ii.sigma21.mean, k_band_strain,
                                k_stage_slope_half_width, 5);
    // G^ep,− at the γo level nearest band B's strain.
    const auto nearest =
        std::min_element(rows.begin(), rows.end(), [](const auto& a, const auto& b) {
            return std::abs(a.gamma_o - k_band_strain) < std::abs(b.gamma_o - k_band_strain);
        });
    out.G_minus = nearest->G_minus.mean;
    out.B2_plus = mean_over_levels(rows, &analysis::Table2Row::B2_plus);
    out.B2_minus = mean_over_levels(rows, &analysis::Table2Row::B2_minus);
    out.B1_zero = mean_over_levels(rows, &analysis::Table2Row::B1_zero);
    out.B1_plus = mean_over_levels(rows, &analysis::Table2Row::B1_plus_control);
    out.B1_minus = mean_over_levels(rows, &analysis::Table2Row::B1_minus_control);
    for (double v : {out.G_plus, out.G_minus, out.B2_plus, out.B2_minus, out.B1_zero, out.B1_plus,
                     out.B1_minus})
        if (!std::isfinite(v)) {
            out.why_not =
                "a modulus of the model is not measured (Series II slope at 1.6 % or "
                "Table 2)";
            return out;
        }
    // Inside a loading band's core (dγ'' < 0) the law is G^ep,+ dγ + B2^ep,− dγ'' = const (less
    // B1's term): harmonic, a band of finite width, where k² = G^ep,+/B2^ep,− > 0; exponential,
    // no core of its own, where k² < 0, which is why the paper's moduli (3 / −16) needed a zone
    // that softens (−1 / −16 > 0).
    out.core_k2 = estimate_of({out.G_plus / out.B2_minus});
    analysis::GradientModelParams p;
    p.name = "this campaign's moduli";
    p.L = 0.5 * nominal_l2(s);
    p.gamma_o = k_band_strain;
    p.dgamma_bar = k_band_increment;
    p.G_plus = analysis::PiecewiseLinear::constant(out.G_plus);
    p.G_minus = out.G_minus;
    p.B2_plus = out.B2_plus, p.B2_minus = out.B2_minus;
    // As analysis::paper_B1_coupled: Table 2's three values, and none as |dγ'|/dγ -> 0.
    const double t04 = std::atan(0.4), pi = std::numbers::pi;
    p.B1 = {{0.0, t04, 0.5 * pi, pi - t04, pi}, {0.0, out.B1_plus, out.B1_zero, out.B1_minus, 0.0}};
    p.has_weak_zone = true;
    p.weak_zone = {0.0, k_weak_half_width, -1.0};
    const auto weak = analysis::solve_gradient_model(p);
    if (weak.converged) {
        out.weak_zone_peak_to_mean = estimate_of({weak.peak_to_mean()});
    } else {
        out.why_not = "with the weak zone: " + weak.diagnostic;
    }
    return out;
}

}  // namespace demlab::reproduce
