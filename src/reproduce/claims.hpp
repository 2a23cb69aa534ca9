#pragma once
// The paper's quantitative statements beside what this reproduction measured, and the verdict.
//
// Verdict rule: the measured value's 95 % interval (mean ± t·se) must overlap the paper's range to
// "agree", and be narrow enough to have disagreed: its half-width (the smallest difference from
// the paper's value it can detect) must not exceed the row's relevant difference, else the row is
// "inconclusive". With two or more packings the packing is the unit of replication: each row is
// measured on every packing alone and the interval is Student's t over those values (t with
// packings − 1 degrees of freedom). With one packing the samples within it give a lower bound of
// the uncertainty. A value resting on fewer than two samples is "not measured at this scale".

#include <limits>
#include <string>
#include <vector>

#include "reproduce/measurements.hpp"

namespace demlab::reproduce {

enum class Verdict { agrees, disagrees, inconclusive, not_measured, no_paper_value };
std::string_view to_string(Verdict v);

struct Claim {
    std::string quantity;    ///< what is compared
    std::string where;       ///< the paper's section or table
    std::string paper_text;  ///< the paper's statement, e.g. "50–80 D50² p0"
    double paper_lo = -std::numeric_limits<double>::infinity();
    double paper_hi = std::numeric_limits<double>::infinity();
    bool measured = false;
    double value = 0.0, standard_error = 0.0, t_critical = 0.0;
    int samples = 0;
    /// The difference from the paper that matters (a fourth of the paper's value, or half its
    /// range, unless the row says otherwise); NaN: none (one-sided statements).
    double relevant = std::numeric_limits<double>::quiet_NaN();
    double detectable = std::numeric_limits<double>::quiet_NaN();  ///< t·se, set by the judge
    bool over_packings = false;  ///< the interval is over packings (else within one)
    std::string samples_text;    ///< what the samples are
    std::string note;            ///< why not measured, or a caveat
    Verdict verdict = Verdict::not_measured;
};

/// Every statement the report lists, always in the same order; unmeasured ones say why.
std::vector<Claim> compare_with_paper(const Measurements& m, const ScaleSettings& s);

}  // namespace demlab::reproduce
