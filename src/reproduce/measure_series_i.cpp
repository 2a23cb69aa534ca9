// Series I (§4.1): microbands from the void cells recorded at small strain, and the persistent
// shear band from the strain profiles γ(x2).
#include <cmath>
#include <cstdio>

#include "analysis/in_band_moduli.hpp"
#include "analysis/shear_bands.hpp"
#include "reproduce/band_data.hpp"
#include "reproduce/measure_parts.hpp"
#include "reproduce/void_data.hpp"
#include "store/payload_reader.hpp"

namespace demlab::reproduce {
namespace {

struct Samples {
    std::vector<double> spacing, thickness, f2, f3, band, since, band_cumulative, first_band;
    std::vector<double> softening_paper, softening_persistent;
    std::vector<double> band_G_plus, band_B2_minus, band_B2_plus;
    std::vector<double> thickness_normal, null_thickness_normal, theta;
};

// §6.2.1: band C's interval and its length (the stress change while the band takes over).
constexpr double k_softening_from = 0.020, k_softening_length = 0.005;

// §4.1: band C "has a thickness of about 20 D50" in the profile of γ relative to the undeformed
// assembly at γ̄ = 2.5 % (Fig. displacements_250b).
constexpr double k_band_profile_strain = 0.025;
constexpr double k_band_search = 10.0;  // D50 about the persistent track's last position

// The row of `p` whose mean strain is nearest `at`.
std::size_t row_near(const analysis::StrainProfiles& p, double at) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < p.mean_gamma.size(); ++k)
        if (std::abs(p.mean_gamma[k] - at) < std::abs(p.mean_gamma[best] - at)) best = k;
    return best;
}

// §6.2.1's in-band moduli over [from, from + k_softening_length] (the band's first 0.5 % as a
// persistent band): each slice's dγ and dγ″ over it, against the cell's stress change.
void measure_in_band_moduli(const std::filesystem::path& path, const analysis::StrainProfiles& p,
                            double from, double dsigma21, Samples& out) {
    const double to = from + k_softening_length;
    if (!std::isfinite(dsigma21) || p.mean_gamma.empty() || p.mean_gamma.back() < to) return;
    const std::size_t a = row_near(p, from), b = row_near(p, to);
    if (b <= a) return;
    const auto gamma_pp = read_profile_rows(path, "/profiles/gamma_pp_measured");
    if (gamma_pp.size() != p.gamma.size()) return;
    std::vector<double> dgamma, dgamma_pp;
    for (std::size_t j = 0; j < p.gamma[a].size(); ++j) {
        dgamma.push_back(p.gamma[b][j] - p.gamma[a][j]);
        dgamma_pp.push_back(gamma_pp[b][j] - gamma_pp[a][j]);
    }
    const analysis::InBandModuli m = analysis::in_band_moduli(dgamma, dgamma_pp, dsigma21);
    if (std::isfinite(m.G_core)) out.band_G_plus.push_back(m.G_core);
    if (std::isfinite(m.B2_core)) out.band_B2_minus.push_back(m.B2_core);
    if (std::isfinite(m.B2_flanks)) out.band_B2_plus.push_back(m.B2_flanks);
}

void measure_run(const std::filesystem::path& path, const ScaleSettings& s, Samples& out) {
    for (const auto& snap : read_void_cells(path)) {
        if (snap.cells.empty()) continue;
        const auto m = analysis::microband_measures(snap.cells, snap.l1, snap.l2, snap.offset);
        out.spacing.push_back(m.spacing);
        out.thickness.push_back(m.thickness);
        out.f2.push_back(m.area_fraction_above[0]);
        out.f3.push_back(m.area_fraction_above[1]);
        const auto axes = analysis::microband_axes(snap.cells, snap.l1, snap.l2, snap.offset);
        out.thickness_normal.push_back(axes.thickness_normal);
        out.null_thickness_normal.push_back(axes.null_thickness_normal);
        out.theta.push_back(axes.theta);
    }
    const auto payload = store::PayloadReader::open(path);
    const auto gamma = payload.read("/timeseries/gamma").data;
    const auto sigma21 = payload.read("/timeseries/sigma21").data;
    const auto change = [&](double from) {
        return stress_change(gamma, sigma21, from, k_softening_length);
    };
    out.softening_paper.push_back(change(k_softening_from));
    const analysis::StrainProfiles p = read_strain_profiles(path);
    if (p.gamma.size() < 2 || p.mean_gamma.back() - p.mean_gamma.front() < s.band_window) return;
    analysis::BandOptions o;
    o.window = s.band_window;
    o.step = s.band_step;
    const analysis::BandAnalysis a = analysis::find_bands(p, o);
    // The first band of any kind (the paper's band A, non-persistent, from about 0.5 %).
    double first = NAN;
    for (const auto& t : a.tracks)
        if (!(t.first_active >= first)) first = t.first_active;
    if (std::isfinite(first)) out.first_band.push_back(first);
    // The persistent band: active in the last window, the longest-running if several.
    const analysis::BandTrack* best = nullptr;
    for (const auto& t : a.tracks)
        if (t.persistent && (!best || t.persistent_since < best->persistent_since)) best = &t;
    if (best) {
        out.band.push_back(best->thicknesses.back());
        out.since.push_back(best->persistent_since);
        out.softening_persistent.push_back(change(best->persistent_since));
        measure_in_band_moduli(path, p, best->persistent_since, change(best->persistent_since),
                               out);
        if (p.mean_gamma.back() >= k_band_profile_strain)
            out.band_cumulative.push_back(analysis::cumulative_band(p, k_band_profile_strain,
                                                                    best->positions.back(),
                                                                    k_band_search)
                                              .thickness);
    }
}

}  // namespace

double stress_change(const std::vector<double>& gamma, const std::vector<double>& sigma21,
                     double from, double length) {
    // σ21 at one strain: the mean over the outputs within ±k_stress_window (NaN beyond the run).
    const auto near = [&](double at) {
        if (gamma.empty() || at + k_stress_window > gamma.back()) return double(NAN);
        double sum = 0.0;
        int count = 0;
        for (std::size_t k = 0; k < gamma.size() && k < sigma21.size(); ++k)
            if (std::abs(gamma[k] - at) <= k_stress_window) sum += sigma21[k], ++count;
        return count > 0 ? sum / count : double(NAN);
    };
    return near(from + length) - near(from);
}

SeriesI measure_series_i(const std::vector<std::filesystem::path>& runs, const ScaleSettings& s) {
    SeriesI out;
    out.runs = static_cast<int>(runs.size());
    Samples x;
    std::string failures;
    for (const auto& path : runs) {
        try {
            measure_run(path, s, x);
        } catch (const std::exception& e) {  // one unreadable run is reported, not fatal
            failures += (failures.empty() ? "" : "; ") + path.filename().string() + ": " + e.what();
        }
    }
    out.microband_spacing = estimate_of(x.spacing);
    out.microband_thickness = estimate_of(x.thickness);
    out.microband_thickness_normal = estimate_of(x.thickness_normal);
    out.microband_null_thickness_normal = estimate_of(x.null_thickness_normal);
    out.microband_theta = estimate_of(x.theta);
    out.fraction_above_2 = estimate_of(x.f2);
    out.fraction_above_3 = estimate_of(x.f3);
    out.band_thickness = estimate_of(x.band);
    out.band_thickness_cumulative = estimate_of(x.band_cumulative);
    out.persistent_since = estimate_of(x.since);
    out.first_band_at = estimate_of(x.first_band);
    out.softening_paper_interval = estimate_of(x.softening_paper);
    out.softening_after_persistent = estimate_of(x.softening_persistent);
    out.band_G_plus = estimate_of(x.band_G_plus);
    out.band_B2_minus = estimate_of(x.band_B2_minus);
    out.band_B2_plus = estimate_of(x.band_B2_plus);
    if (runs.empty()) {
        out.why_not_microbands = out.why_not_band = "no Series I run at this scale";
        return out;
    }
    if (out.microband_spacing.n == 0) out.why_not_microbands = "no periodic microband pattern";
    if (out.band_thickness.n == 0) {
        char buf[128];
        std::snprintf(buf, sizeof buf, "no persistent band in windows of %.3g to γ = %.3g",
                      s.band_window, s.gamma_max_i);
        out.why_not_band = buf;
    }
    if (!failures.empty()) {
        out.why_not_microbands += (out.why_not_microbands.empty() ? "" : "; ") + failures;
        out.why_not_band += (out.why_not_band.empty() ? "" : "; ") + failures;
    }
    return out;
}

}  // namespace demlab::reproduce
