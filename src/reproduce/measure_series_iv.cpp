// Series IV (paper §5.3.2, Table 2): each payload is one increment; the increment its condition
// imposed at the reading levels (as `demlab analyze table2` takes it) and dσ21 from its summary.
#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

namespace {
analysis::IncrementSample increment_of(const PayloadData& r) {
    const auto& loading = r.spec["loading"];
    const auto& inc = loading["increment"];
    const double size = inc.value("size", 0.0), ratio = inc.value("gradient_ratio", 0.4);
    const int sign = inc.value("sign", 1);
    analysis::IncrementSample x;
    x.gamma_o = loading["gamma_o"].get<double>();
    x.condition = loading["condition"].get<int>();
    x.dsigma21 = r.summary.at("dsigma21").get<double>();
    switch (x.condition) {
        case 1:
            x.dgamma = sign * size;
            break;
        case 2:
            x.dgamma_p = size;
            break;
        case 3:
            x.dgamma_pp = sign * size;
            break;
        case 4:
            x.dgamma = size, x.dgamma_p = ratio * size;
            break;
        case 5:
            x.dgamma = -size, x.dgamma_p = ratio * size;
            break;
        default:
            break;  // incremental_moduli names the bad condition
    }
    return x;
}
}  // namespace

SeriesIV measure_series_iv(const std::vector<PayloadData>& runs) {
    SeriesIV out;
    std::vector<analysis::IncrementSample> samples;
    for (const auto& r : runs)
        if (r.summary.contains("dsigma21")) samples.push_back(increment_of(r));
    out.increments = samples.size();
    try {
        out.rows = analysis::incremental_moduli(samples);
    } catch (const analysis::FitError& e) {
        out.why_not = e.what();
    }
    return out;
}

}  // namespace demlab::reproduce
