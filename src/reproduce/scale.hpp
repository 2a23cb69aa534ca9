#pragma once
// The sizes of a reproduction: how many disks, seeds, shapes and strains each scale runs. The
// paper's campaign (10,020 disks, Series III n = 1..8, Series IV at seven γo) is `full`; `small`
// and `tiny` shrink it so that it fits a workstation or a CI job.

#include <string>
#include <string_view>
#include <vector>

namespace demlab::reproduce {

enum class Scale { tiny, small, full };

/// Throws std::invalid_argument naming --scale and the accepted values.
Scale parse_scale(std::string_view text);
std::string_view to_string(Scale s);

struct ScaleSettings {
    Scale scale = Scale::tiny;
    int particles = 0;
    std::vector<int> seeds;  ///< one assembly per seed; every series uses all of them
    /// assembly.generate.sizes of every packing: true "paper_cell_height" (the default: a cell of
    /// 10,020 disks 134 D50 high, the paper's, so n = 8 reaches the paper's γ''), false
    /// "power_law" (128.3 D50; the campaigns before 2026-12-25, docs/power-law/).
    bool paper_cell_height_sizes = true;
    /// assembly.generate.relaxation of every packing: false "local_damping" (the default: the
    /// campaigns in docs/ were measured on such packings), true "fire" (generated about 10x
    /// faster at 10,020 disks with the same e, z and fabric, but about twice the small-strain
    /// B2: another campaign, not another sample of the same one; docs/physics.md).
    bool fire_relaxation = false;
    int slices = 0;  ///< profile slices: one Series II/III sample per slice
    double profile_interval = 0.0;
    double timeseries_interval = 0.0;
    double inertial_number = 1e-4;
    double gamma_max_ii = 0.0;    ///< Series II total strain
    double gamma_max_iii = 0.0;   ///< Series III peak amplitude
    std::vector<int> n_iii;       ///< Series III shapes
    int phases_iii = 2;           ///< Series III phases per shape (phases_for)
    std::vector<double> gamma_o;  ///< Series IV uniform stages
    int n_iv = 1;                 ///< Series IV sinusoid (slices a multiple of 4 n_iv)
    /// Series IV: each condition's increment is sized so that no level of the cell is strained by
    /// more than this (Increment::peak_strain). Conditions 2 and 3 strain the levels away from
    /// the reading ones by 1/k and 2/k^2 times their driving increment: at one size for all, an
    /// increment of dgamma'' D50^2 = 1e-3 at n = 2 sheared the 10,020-disk cell by 10 % on average.
    double iv_peak_strain = 1e-3;
    /// Series IV's loading rate, stage and increment. On 2,000 disks at γo = 0.5 % the default
    /// I = 1e-4 left the unloading moduli off those at I = 1e-5 by more than their scatter
    /// (G^ep,− +12 ± 2 p0 on 115, B2^ep,− +97 ± 11 D50² p0, three packings), I = 3e-5 did not;
    /// at γo = 1 % (four packings, against the finest reference) every rate was within the
    /// packings' scatter (bench/results/series_iv_rates_2000_*_2026-12-22.txt). 3e-5 costs
    /// three times the default's steps, a few minutes of the full campaign.
    double iv_inertial_number = 3e-5;
    /// Series I (unconstrained): total strain (0: no Series I job), the strains at which void
    /// cells are recorded over void_increment, and the shear-band windows.
    double gamma_max_i = 0.0;
    std::vector<double> void_strains;
    double void_increment = 1e-4;
    double band_window = 0.005, band_step = 0.0025;
    /// Initial (small-strain) moduli are the slope of σ21 over 0 <= γ <= this strain, taken from
    /// runs of their own ("moduli" jobs: Series III with each n at its γ' = 0 phase to twice
    /// this strain, Series II to the largest of kModulusWindowFactors, with outputs every tenth
    /// of it) at the large-strain runs' numerics. Slower numerics buy nothing here since
    /// rattlers get no body force: in Series II the default's G' over this window is within
    /// 0.8 % of the slow reference's on each of six 2,000-disk packings and 0.05 % on three of
    /// 10,020, as close as I = 3e-5 with fraction 0.1 and damping 0.1 at 7× the CPU
    /// (bench/results/moduli_rates_*_2026-12-22.txt).
    double small_strain_limit = 5e-4;
    /// Phases per shape of the Series III moduli runs (moduli_phases_for): each puts other
    /// slices on the γ' = 0 levels, so G' per shape averages more independent slices.
    int moduli_phases = 1;
};

/// The strain windows of Series II's modulus table (SmallStrain::windows), as multiples of
/// small_strain_limit; the Series II moduli runs go to the largest.
inline constexpr double kModulusWindowFactors[] = {0.2, 0.4, 1.0, 2.0, 3.0, 4.0};

ScaleSettings settings_for(Scale s);

/// Cell height (D50) the plan expects for s.particles: the generated packings take 1.65 D50² per
/// disk (2,000 disks: l2 = 57.4 D50) in a square cell. The runner records the increment's real
/// peak strain in each summary (`increment_peak_strain`).
double nominal_l2(const ScaleSettings& s);

/// Series IV: the increment size of a condition (1..5) that meets s.iv_peak_strain on a cell of
/// nominal_l2(s).
double iv_increment_size(const ScaleSettings& s, int condition);

/// The Series III phases of shape n: the first puts the centres of slices at sin θ = ±1, where
/// γ' = 0 (the paper's samples for Fig. Gammapp and G'), the others shift the slices by
/// fractions of a slice so that the bins of |γ'/γ| between are filled too.
std::vector<double> phases_for(const ScaleSettings& s, int n);

/// The Series III moduli runs' phases of shape n: the first of phases_for, then shifted by whole
/// slices (up to half a wavelength, M/2n slices, where the pattern repeats with the opposite
/// sign), so that slice centres stay on γ' = 0 and other slices sample it. At most M/2n phases.
std::vector<double> moduli_phases_for(const ScaleSettings& s, int n);

/// `--packings N`: the scale's settings with seeds 1..N (N >= 1).
ScaleSettings with_packings(ScaleSettings s, int packings);
/// s with its packings made with the sizes law named (power_law, paper_cell_height); throws
/// std::invalid_argument naming --sizes and the allowed names.
ScaleSettings with_sizes(ScaleSettings s, const std::string& sizes);
/// s with its packings relaxed the way named (local_damping, fire); throws std::invalid_argument
/// naming --relaxation and the allowed names.
ScaleSettings with_relaxation(ScaleSettings s, const std::string& relaxation);

}  // namespace demlab::reproduce
