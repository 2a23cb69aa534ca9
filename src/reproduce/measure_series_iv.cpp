// Series IV (paper §5.3.2, Table 2): each payload is one increment; the increment its condition
// imposed at the reading levels (as `demlab analyze table2` takes it) and dσ21 from its summary,
// less the relaxation its hold measured where its reading levels stop straining (conditions 2, 3).
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

SeriesIV measure_series_iv(const std::vector<PayloadData>& runs) {
    SeriesIV out;
    std::vector<analysis::IncrementSample> samples;
    for (const auto& r : runs)
        if (r.summary.contains("dsigma21")) samples.push_back(imposed_increment(r.spec, r.summary));
    for (const auto& x : samples)
        ++(x.hold ? out.holds : x.uniform_control ? out.uniform_controls : out.increments);
    try {
        out.rows = analysis::incremental_moduli(samples);
        for (const auto& row : out.rows) {
            out.without_hold += static_cast<std::size_t>(row.without_hold);
            out.read_as_measured += static_cast<std::size_t>(row.read_as_measured);
        }
    } catch (const analysis::FitError& e) {
        out.why_not = e.what();
    }
    return out;
}

}  // namespace demlab::reproduce
