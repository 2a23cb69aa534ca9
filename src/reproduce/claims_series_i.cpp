// The rows of Series I (microbands, the persistent band) and of §6.2.2's band model.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "reproduce/claim_rows.hpp"
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce::detail {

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

}  // namespace demlab::reproduce::detail
