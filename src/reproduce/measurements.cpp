#include "reproduce/measurements.hpp"

#include <cmath>

#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {

const Estimate* stage_slope_at(const SeriesII& ii, double gamma_o) {
    for (const auto& x : ii.slope_at_gamma_o)
        if (std::abs(x.gamma_o - gamma_o) <= 1e-9 * std::abs(gamma_o)) return &x.slope;
    return nullptr;
}

Estimate estimate_of(const std::vector<double>& values) {
    Estimate e;
    double sum = 0.0;
    for (double v : values)
        if (std::isfinite(v)) sum += v, ++e.n;
    if (e.n == 0) {
        e.mean = NAN;
        return e;
    }
    e.mean = sum / e.n;
    double ss = 0.0;
    for (double v : values)
        if (std::isfinite(v)) ss += (v - e.mean) * (v - e.mean);
    e.standard_error = e.n > 1 ? std::sqrt(ss / (e.n - 1) / e.n) : 0.0;
    return e;
}

Measurements measure(const Plan& plan, const std::vector<JobOutcome>& outcomes) {
    Measurements m;
    std::vector<PayloadData> ii, iii, iv, moduli_ii, moduli_iii;
    std::vector<std::filesystem::path> series_i;
    for (std::size_t i = 0; i < plan.jobs.size() && i < outcomes.size(); ++i) {
        const auto& job = plan.jobs[i];
        if (!outcomes[i].ok) {
            m.failed_jobs.push_back(job.name + ": " + outcomes[i].error);
            continue;
        }
        if (job.series_name == "assembly") continue;
        if (job.series_name == "I") {  // read by measure_series_i: void cells and profiles
            series_i.push_back(outcomes[i].payload);
            continue;
        }
        try {
            PayloadData d = read_payload(outcomes[i].payload);
            if (m.code_version.empty()) m.code_version = d.summary.value("code_version", "");
            const bool moduli = job.series_name == "moduli";
            const std::string series = job.spec["series"].get<std::string>();
            (series == "II"    ? (moduli ? moduli_ii : ii)
             : series == "III" ? (moduli ? moduli_iii : iii)
                               : iv)
                .push_back(std::move(d));
        } catch (const std::exception& e) {
            m.failed_jobs.push_back(job.name + ": unreadable payload: " + e.what());
        }
    }
    m.series_i = measure_series_i(series_i, plan.settings);
    m.series_ii = measure_series_ii(ii, plan.settings);
    m.small_strain = measure_small_strain(moduli_ii, moduli_iii, plan.settings);
    m.series_iii = measure_series_iii(iii, m.series_ii, plan.settings);
    m.series_iii_local = measure_series_iii_local(iii, m.series_iii.edges_p);
    m.series_iv = measure_series_iv(iv);
    return m;
}

}  // namespace demlab::reproduce
