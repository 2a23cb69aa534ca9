#pragma once
// Series IV incremental moduli (paper §5.3, Table 2) from the increments of a campaign:
//     dσ21 ≈ G^ep dγ + B1 |dγ'| + B2^ep dγ''
// with loading and unloading values of G^ep and B2^ep:
//     G^ep,+ / G^ep,-   condition 1, dγ/γo > 0 / < 0:      dσ21 / dγ
//     B1 (dγ = 0)       condition 2:                        dσ21 / |dγ'|
//     B1 (ratio +0.4)   condition 4 (dγ > 0):               (dσ21 − G^ep,+ dγ) / |dγ'|
//     B1 (ratio −0.4)   condition 5 (dγ < 0):               (dσ21 − G^ep,− dγ) / |dγ'|
//     B2^ep,+ / B2^ep,- condition 3, dγ''/γo > 0 / < 0:     dσ21 / dγ''
// Each modulus is the mean over the samples (seeds, phases) at one γo with its standard error.
// Loading and unloading are judged against the stage's direction, and B1 (|dγ'| has no sign) is
// taken in it: a mirrored campaign (γo < 0, every increment and dσ21 negated) gives the same table.
//
// A state reached at a finite loading rate relaxes once its loading stops or reverses: at the
// default inertial number 1e-4 the reading levels of a Series IV increment lose ~0.017 p0 over a
// 1e-3-strain increment of condition 3 whatever its sign (2,000 disks, γo = 1 %), as much as
// B2^ep dγ'' itself. A hold (the condition's duration and reading levels, no increment) measures
// that relaxation, and the increments that stop or reverse the stage's loading at their reading
// levels (conditions 1 and 5 against γo, 2, 3) have the hold of their seed, γo and condition
// subtracted where one is given. Increments that continue the loading (condition 1 with
// dγ/γo > 0, and 4) are read as measured: the state goes on along the stage's curve and never
// relaxes as a hold does, and G^ep,+ is "simply the slope of the stress-strain curve" (§5.3.2).
// Subtracting a hold there added +15…+27 p0 to G^ep,+ on 10,020 disks, where the raw increment
// matches Series II's slope at γo.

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
    long long seed = 0;      ///< packing: a hold corrects the increments of its own seed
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
        B1_minus;                ///< D50 p0: dγ = 0, ratio +0.4 (loading), −0.4 (unloading)
    Estimate B2_plus, B2_minus;  ///< D50² p0
    int holds_subtracted = 0;    ///< increments of this γo whose hold was subtracted
    int without_hold = 0;        ///< increments of this γo that stop the loading, with no hold
    int continued_loading = 0;   ///< increments of this γo read as measured (no hold needed)
};

/// True for an increment that continues the stage's loading at its reading levels (condition 1
/// with dγ/γo > 0, condition 4): it is read as measured, without its hold.
bool continues_loading(const IncrementSample& s);

/// One row per distinct γo (relative tolerance 1e-9), increasing; holds are subtracted first from
/// the increments that do not continue the loading (a γo level with only holds still gets its
/// row, with nothing measured). A modulus without samples
/// is left unmeasured (n = 0), as are B1 at ±0.4 when their γo has no condition 1 sample of the
/// matching sign (G^ep± is needed to separate B1). Throws FitError naming the sample index and
/// field when a condition is outside 1..5, a value is not finite, or the increment that a
/// condition divides by is zero.
std::vector<Table2Row> incremental_moduli(std::span<const IncrementSample> samples);

}  // namespace demlab::analysis
