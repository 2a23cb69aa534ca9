#pragma once
// What a reproduction measures from its payloads (units: stresses p0, lengths D50):
// Series II's reference curve, peak and dilation rate; the small-strain moduli G' per shape and
// the fit G' ≈ G0 + B2 γ''/γ with the microband spacing; Series III's averaged curves per ratio
// bin; Series IV's Table 2. Every value carries its standard error and sample count.

#include <cmath>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "analysis/correlation.hpp"
#include "analysis/incremental_moduli.hpp"
#include "analysis/moduli_fit.hpp"
#include "analysis/phase_fold.hpp"
#include "reproduce/plan.hpp"
#include "reproduce/pool.hpp"

namespace demlab::reproduce {

using analysis::Estimate;

/// Mean of a sample (n = 0: mean NaN), standard error sd/√n (0 for n = 1).
Estimate estimate_of(const std::vector<double>& values);

/// The slope of Series II's σ21/p0–γ curve at a Series IV γo, one sample per run: the paper's
/// G^ep,+ is "simply the slope of the stress-strain curve" (§5.3.2), so condition 1+ must match it.
struct StageSlope {
    double gamma_o = 0.0;
    Estimate slope;  ///< p0
};

/// Half-width of the γ window whose least-squares slope is StageSlope (clipped at the run's ends):
/// four Series IV increments wide, to average the 10,020-disk curve's jitter at a 1e-4 spacing;
/// a centred fit gives the tangent of a quadratic curve exactly.
inline constexpr double k_stage_slope_half_width = 0.002;

struct SeriesII {
    int runs = 0;
    analysis::AveragedCurve sigma21;  ///< σ21/p0 against γ, mean over the runs
    Estimate peak_sigma21, gamma_at_peak, max_dilation_rate;
    std::vector<StageSlope> slope_at_gamma_o;  ///< at ScaleSettings::gamma_o
    double gamma_max = 0.0;
};

/// Series II's slope at the γo level `gamma_o` (relative tolerance 1e-9); null where none.
const Estimate* stage_slope_at(const SeriesII& ii, double gamma_o);

/// G' = ∂σ21/∂γ over 0 <= γ <= the small-strain limit, at one shape (n = 0: Series II).
struct ModulusPoint {
    int n = 0;
    double ratio_pp = 0.0;  ///< γ''D50²/γ
    Estimate G;             ///< over the samples (slices with γ' ≈ 0)
};

/// Series II's cell modulus over one strain window 0 <= γ <= strain, one sample per run. The
/// paper (§5.3.1) gives no window, and G' falls fast from the elastic tangent as contacts start
/// to slide, so the table of windows says how much G0 depends on that choice.
struct ModulusWindow {
    double strain = 0.0;
    Estimate slope;   ///< least-squares slope of σ21/p0 over the window
    Estimate secant;  ///< σ21/p0 at the window's end over its strain
};

/// (G0, B2) fitted with G' taken over 0 <= γ <= strain (the shapes' runs reaching it).
struct WindowFit {
    double strain = 0.0;
    std::optional<analysis::SmallStrainModuli> fit;
};

struct SmallStrain {
    std::vector<ModulusPoint> points;
    std::vector<ModulusWindow> windows;  ///< Series II, from its moduli runs
    std::vector<WindowFit> window_fits;  ///< at each of kModulusWindowFactors that the runs reach
    std::optional<analysis::SmallStrainModuli> fit;
    std::optional<analysis::MicrobandSpacing> spacing;
    std::string why_not;  ///< why fit or spacing is missing
    /// §5.3.1, γ' and the initial stiffness: per Series III shape, G' of its slices at
    /// k_zero_first_gradient <= |γ'D50/γ| < k_moderate_first_gradient over G' of its γ' ≈ 0
    /// slices, less 1; the mean over the shapes that have both.
    Estimate first_gradient_effect;
    int first_gradient_shapes = 0;
    std::string why_not_first_gradient;
};

struct SeriesIII {
    int runs = 0;
    std::size_t samples = 0, skipped = 0;  ///< slices folded; unstrained slices skipped
    std::vector<double> edges_pp, edges_p;
    std::vector<analysis::AveragedCurve> bins;
    /// Slope of σ21 at gamma_ref against γ''/γ (Series II included as 0): < 0 is hardening.
    std::optional<analysis::LineFit> hardening;
    /// §5.2: at |γ'D50/γ| >= 0.4 the hardening of a negative γ'' "is entirely counteracted by
    /// the softening influence of the first gradient": σ21 of those bins at gamma_ref less
    /// Series II's, over the shapes.
    Estimate steep_gradient_excess;
    double gamma_steep = 0.0;  ///< the γ of steep_gradient_excess
    double gamma_ref = 0.0;
    /// §5.2, Fig. Gammap_3: the σ21/p0 levels whose contours close into loops in the γ–|γ'|
    /// plane of the largest n. Along each proportional path (a bin of |γ'D50/γ|) σ21 rises to a
    /// peak and softens; a level closes inside the explored plane when it lies below the highest
    /// peak (loop_level_high) and above both the steepest bin's peak and every path's σ21 at
    /// the end of its reach (loop_level_low). One value per measurement; the interval is over
    /// packings.
    Estimate loop_level_low, loop_level_high;
    int loop_n = 0;     ///< the shape of the loops (the largest n)
    int loop_bins = 0;  ///< |γ'D50/γ| bins with a curve
    std::string why_not_loops;
    std::string why_not;
};

/// Series III's local responses (§5.4–§5.6), from the same runs as SeriesIII.
struct SeriesIIILocal {
    int runs = 0;
    /// §5.5, from the last two snapshots of each run of the largest n, rattlers (< 2 contacts)
    /// excluded: per run, the ratio of its slices' mean particle rotation to the mean-field
    /// rotation −γ/2 (analysis::rotation_ratio); the mean over runs.
    Estimate rotation_ratio;
    /// §5.5: per run, the median over its slices strained at least half as fast as its fastest of
    /// the spread of the rotation increments between the snapshots over |Δγ|/2
    /// (analysis::spin_spread: standard deviation, and robust).
    Estimate spin_ratio, spin_ratio_robust;
    /// One slice of a run of the largest n, in the last row (the rotation figure).
    struct RotationPoint {
        int n = 0;
        double phi = 0.0, height = 0.0, rotation_mean = 0.0, mean_field = 0.0;
    };
    std::vector<RotationPoint> rotations;
    /// §5.6: folded slices that reach γ = 4 %: σ21/p0 at 1 % and 4 %, and less the mean of their
    /// group (same n, same |γ'/γ| bin), so that the correlation is that of the spread about one
    /// loading path, as among the paper's 96 samples of one path.
    struct StrengthSample {
        int n = 0;
        double ratio_p = 0.0, at_1 = 0.0, at_4 = 0.0, deviation_1 = 0.0, deviation_4 = 0.0;
    };
    std::vector<StrengthSample> strengths;
    int strength_groups = 0;
    std::optional<analysis::Correlation> strength_correlation;
    double strength_sd_1 = 0.0, strength_sd_4 = 0.0;  ///< spread about the group means
    /// Folded samples of the run shape with the weakest γ'' (the smallest n), a few points each:
    /// σ21/p0 over the γ–|γ'| plane (the contour figure).
    struct PlanePoint {
        int n = 0;
        double gamma = 0.0, gamma_p = 0.0, sigma21 = 0.0;  ///< γ' as |γ'| D50
    };
    std::vector<PlanePoint> plane;
    /// §5.4: each folded slice's dilation rate dεv/dγ (∂u2/∂x2 against |γ| over the upper half
    /// of its path) against |γ'D50/γ| and against γ''D50²/γ.
    Estimate dilation_rate;
    std::optional<analysis::LineFit> dilation_vs_p, dilation_vs_pp;
    std::string why_not_rotation, why_not_strength, why_not_dilation;
};

struct SeriesIV {
    std::size_t increments = 0;  ///< not counting the holds
    std::size_t holds = 0;       ///< controls (incremental_moduli subtracts them where needed)
    std::size_t uniform_controls = 0;  ///< conditions 4 and 5's dA alone (B1 at ±0.4)
    std::size_t without_hold = 0;      ///< increments that need a hold and have none
    std::size_t read_as_measured = 0;  ///< increments that need no hold (dγ ≠ 0)
    std::vector<analysis::Table2Row> rows;
    std::string why_not;
};

/// Series I (§4.1): microbands from the void cells at small strain (one sample per run and
/// snapshot) and the persistent shear band from the strain profiles (one per run that has one).
/// Half-width of the strain window whose mean σ21 stands for σ21 at one strain in Series I: the
/// 10,020-disk curve jitters by ~0.005 p0 between outputs 1e-4 apart.
inline constexpr double k_stress_window = 5e-4;

struct SeriesI {
    int runs = 0;
    Estimate microband_spacing, microband_thickness;  ///< D50, along x2
    /// D50, normal to the bands (analysis::microband_axes), and the same statistic with the
    /// cells' shear ratios permuted (no bands: what cell size alone gives); θ in degrees to x1.
    Estimate microband_thickness_normal, microband_null_thickness_normal, microband_theta;
    Estimate fraction_above_2, fraction_above_3;  ///< area fractions of |L12/γ̇| > 2, > 3
    Estimate band_thickness;                      ///< D50, the persistent band's last window
    /// D50, the persistent band in the cumulative γ(x2)/γ̄ at γ̄ = 2.5 % (the paper's statistic)
    Estimate band_thickness_cumulative;
    Estimate persistent_since;  ///< γ̄ where it became persistent
    Estimate first_band_at;     ///< γ̄ at the start of the first window with any band
    /// §6.2.1: over γ̄ = 2.0–2.5 %, as band C became persistent, "the shearing stress decreased
    /// by −0.053 p0": σ21/p0 at 2.5 % less at 2.0 % (each the mean over ±k_stress_window), and
    /// the same change over the 0.5 % after this run's own band became persistent.
    Estimate softening_paper_interval, softening_after_persistent;
    /// §6.2.1's moduli inside the band over the same 0.5 % after it became persistent, from the
    /// slices' (dγ, dγ″) (analysis::in_band_moduli): G^ep,+ and B2^ep,− of its core, B2^ep,+ of
    /// its flanks (the paper: −1.2 p0, −6 and about −30 D50² p0 for band C).
    Estimate band_G_plus, band_B2_minus, band_B2_plus;
    std::string why_not_microbands, why_not_band;
};

/// §4.2, Fig. compare_con_uncon: the unconstrained (Series I) and constrained (Series II) curves
/// "begin to differ at a strain of about 0.4 %" and "abruptly diverge at a strain of 2.1 %": the
/// first γ where Series II's σ21 exceeds Series I's by more than k_stresses_part, and the
/// smallest γ from which it stays so (mean curves of the runs measured together).
struct SeriesComparison {
    Estimate stresses_part_at, stresses_diverge_from;
    std::string why_not;
};
inline constexpr double k_stresses_part = 0.01;  ///< p0

/// §6.2.2's one-dimensional band model (analysis/gradient_model.hpp) with this campaign's moduli
/// in place of the paper's: Series II's loading modulus at γ = 1.6 % (band B's strain), G^ep,−
/// at the nearest γo, Table 2's B2^ep,± and B1 (dγ = 0 and the ±0.4 controls, coupled as
/// analysis::paper_B1_coupled) averaged over the γo levels, an increment of 0.5 % on half the
/// cell height.
struct BandModel {
    double G_plus = NAN, G_minus = NAN, B2_plus = NAN, B2_minus = NAN;
    double B1_zero = NAN, B1_plus = NAN, B1_minus = NAN;
    /// k² = G^ep,+/B2^ep,− (1/D50²): > 0 lets a loading band core be harmonic (a band without
    /// any softening), < 0 does not (the paper's 3 / −16).
    Estimate core_k2;
    /// With a weak zone G^ep,+ = −1 p0 over 3 D50 at the band's centre, from the uniform start.
    Estimate weak_zone_peak_to_mean;
    std::string why_not;
};

struct Measurements {
    SeriesI series_i;
    SeriesComparison i_vs_ii;
    SeriesII series_ii;
    SmallStrain small_strain;
    SeriesIII series_iii;
    SeriesIIILocal series_iii_local;
    SeriesIV series_iv;
    BandModel band_model;
    /// The code versions that made the payloads read, with how many each (a campaign resumed
    /// with --reuse-payloads mixes the versions whose runs it read back).
    std::map<std::string, int> code_versions;
    std::vector<std::string> failed_jobs;  ///< "name: error"
    /// With two or more packings: the same measurements from each packing's runs alone, in the
    /// order of packing_seeds. The packing is the unit of replication: every interval of the
    /// claims is taken over these (claims.hpp).
    std::vector<Measurements> per_packing;
    std::vector<long long> packing_seeds;
};

Measurements measure(const Plan& plan, const std::vector<JobOutcome>& outcomes);

}  // namespace demlab::reproduce
