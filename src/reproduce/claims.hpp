#pragma once
// The paper's quantitative statements beside what this reproduction measured, and the verdict.
//
// Verdict rule: the measured value's 95 % interval (mean ± t·se, t of Student with the sample's
// degrees of freedom, or the fit's own t) must overlap the paper's range to "agree". A value
// resting on fewer than two samples has no uncertainty and is "not measured at this scale".

#include <limits>
#include <string>
#include <vector>

#include "reproduce/measurements.hpp"

namespace demlab::reproduce {

enum class Verdict { agrees, disagrees, not_measured, no_paper_value };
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
    std::string samples_text;  ///< what the samples are
    std::string note;          ///< why not measured, or a caveat
    Verdict verdict = Verdict::not_measured;
};

/// Every statement the report lists, always in the same order; unmeasured ones say why.
std::vector<Claim> compare_with_paper(const Measurements& m, const ScaleSettings& s);

}  // namespace demlab::reproduce
