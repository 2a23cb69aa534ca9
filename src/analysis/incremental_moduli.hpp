#pragma once
// Series IV incremental moduli (paper §5.3, Table 2) from the increments of a campaign:
//     dσ21 ≈ G^ep dγ + B1 |dγ'| + B2^ep dγ''
// with loading and unloading values of G^ep and B2^ep:
//     G^ep,+ / G^ep,-   condition 1, dγ/γo > 0 / < 0:      dσ21 / dγ
//     B1 (dγ = 0)       condition 2:                        dσ21 / |dγ'|
//     B1 (ratio +0.4)   condition 4 (dγ > 0):               (dσ21 − G^ep,+ dγ) / |dγ'|
//     B1 (ratio −0.4)   condition 5 (dγ < 0):               (dσ21 − G^ep,− dγ) / |dγ'|
//     B1 (±0.4, control) conditions 4, 5:  (dσ21 − dσ21 of its uniform control) / |dγ'|
//     B2^ep,+ / B2^ep,- condition 3, dγ''/γo > 0 / < 0:     dσ21 / dγ''
// Each modulus is the mean over the samples (seeds, phases) at one γo with its standard error.
// Loading and unloading are judged against the stage's direction, and B1 (|dγ'| has no sign) is
// taken in it: a mirrored campaign (γo < 0, every increment and dσ21 negated) gives the same table.
//
// A state reached at a finite loading rate relaxes when its strain stops, by as much as B2^ep dγ''
// of an increment. A hold (the condition's duration and reading levels, no increment) measures
// that relaxation, and the increments whose reading levels stop straining (dγ = 0: conditions 2
// and 3) have the hold of their seed, γo and condition subtracted where one is given. Where the
// reading levels go on straining, loading or unloading (conditions 1, 4, 5), the increment is read
// as measured: loading goes on along the stage's curve (G^ep,+ is "simply the slope of the
// stress-strain curve", §5.3.2) and unloading sticks the sliding contacts, so neither relaxes as a
// hold does. The measurements behind this rule: docs/analysis.md, "Series IV: Table 2".

#include <span>
#include <vector>

namespace demlab::analysis {

/// One Series IV increment as measured (or imposed) at its reading levels.
struct IncrementSample {
    double gamma_o = 0.0;    ///< strain of the uniform stage
    int condition = 1;       ///< Table 1 condition, 1..5
    double dgamma = 0.0;     ///< dγ
    double dgamma_p = 0.0;   ///< |dγ'| (1/D50)
    double dgamma_pp = 0.0;  ///< dγ'' (1/D50²)
    double dsigma21 = 0.0;   ///< dσ21 at the reading levels (p0)
    bool hold = false;       ///< the condition's hold (no increment): a control, not a modulus
    /// Conditions 4 and 5's uniform control (their dA alone, same duration): not a modulus.
    bool uniform_control = false;
    long long seed = 0;  ///< packing: a hold corrects the increments of its own seed
};

/// Mean and standard error over n samples (n = 0: not measured, mean NaN; n = 1: se 0).
struct Estimate {
    double mean = 0.0;
    double standard_error = 0.0;
    int n = 0;
};

struct Table2Row {
    double gamma_o = 0.0;
    Estimate G_plus, G_minus;  ///< p0
    Estimate B1_zero, B1_plus,
        B1_minus;  ///< D50 p0: dγ = 0, ratio +0.4 (loading), −0.4 (unloading)
    /// B1 at ratio ±0.4 against the uniform controls: (dσ21 − dσ21 of the control of the same
    /// seed, γo and condition) / |dγ'|, where such controls were run.
    Estimate B1_plus_control, B1_minus_control;
    Estimate B2_plus, B2_minus;  ///< D50² p0
    int holds_subtracted = 0;    ///< increments of this γo whose hold was subtracted
    int without_hold = 0;        ///< increments of this γo that need a hold, with none
    int read_as_measured = 0;    ///< increments of this γo that need no hold (dγ ≠ 0)
};

/// True for an increment whose reading levels stop straining (dγ = 0: conditions 2 and 3): its
/// dσ21 holds the relaxation of the state at rest, which its hold measures.
bool needs_hold(const IncrementSample& s);

/// One row per distinct γo (relative tolerance 1e-9), increasing; holds are subtracted first from
/// the increments that need one (a γo level with only holds still gets its row, with nothing
/// measured; holds of the other conditions are not used). A modulus without samples
/// is left unmeasured (n = 0), as are B1 at ±0.4 when their γo has no condition 1 sample of the
/// matching sign (G^ep± is needed to separate B1). Throws FitError naming the sample index and
/// field when a condition is outside 1..5, a value is not finite, or the increment that a
/// condition divides by is zero.
std::vector<Table2Row> incremental_moduli(std::span<const IncrementSample> samples);

}  // namespace demlab::analysis
