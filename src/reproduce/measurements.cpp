#include "reproduce/measurements.hpp"

#include <cmath>
#include <iterator>
#include <map>
#include <utility>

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

namespace {
// One packing's (or the pooled) payloads, by what reads them.
struct RunSet {
    std::vector<PayloadData> ii, iii, iv, moduli_ii, moduli_iii;
    std::vector<std::filesystem::path> series_i;

    void append(RunSet&& o) {
        for (auto [to, from] : {std::pair{&ii, &o.ii},
                                {&iii, &o.iii},
                                {&iv, &o.iv},
                                {&moduli_ii, &o.moduli_ii},
                                {&moduli_iii, &o.moduli_iii}})
            std::move(from->begin(), from->end(), std::back_inserter(*to));
        series_i.insert(series_i.end(), o.series_i.begin(), o.series_i.end());
    }
};

void measure_runs(const RunSet& r, const ScaleSettings& s, Measurements& m) {
    m.series_i = measure_series_i(r.series_i, s);
    m.series_ii = measure_series_ii(r.ii, s);
    m.i_vs_ii = compare_series_i_ii(r.ii, r.series_i);
    m.small_strain = measure_small_strain(r.moduli_ii, r.moduli_iii, s);
    m.series_iii = measure_series_iii(r.iii, m.series_ii, s);
    m.series_iii_local = measure_series_iii_local(r.iii, m.series_iii.edges_p);
    m.series_iv = measure_series_iv(r.iv);
    m.band_model = measure_band_model(m.series_ii, m.series_iv, s);
}
}  // namespace

Measurements measure(const Plan& plan, const std::vector<JobOutcome>& outcomes) {
    Measurements m;
    std::map<long long, RunSet> by_packing;
    for (std::size_t i = 0; i < plan.jobs.size() && i < outcomes.size(); ++i) {
        const auto& job = plan.jobs[i];
        if (!outcomes[i].ok) {
            m.failed_jobs.push_back(job.name + ": " + outcomes[i].error);
            continue;
        }
        if (job.series_name == "assembly") continue;
        RunSet& packing = by_packing[job.spec.value("seed", 0LL)];
        if (job.series_name == "I") {  // read by measure_series_i: void cells and profiles
            packing.series_i.push_back(outcomes[i].payload);
            continue;
        }
        try {
            PayloadData d = read_payload(outcomes[i].payload);
            ++m.code_versions[d.summary.value("code_version", "unknown")];
            const bool moduli = job.series_name == "moduli";
            const std::string series = job.spec["series"].get<std::string>();
            (series == "II"    ? (moduli ? packing.moduli_ii : packing.ii)
             : series == "III" ? (moduli ? packing.moduli_iii : packing.iii)
                               : packing.iv)
                .push_back(std::move(d));
        } catch (const std::exception& e) {
            m.failed_jobs.push_back(job.name + ": unreadable payload: " + e.what());
        }
    }
    // Each packing on its own (the unit of replication: claims.cpp takes their spread), then
    // all of them pooled (the tables and figures).
    RunSet pooled;
    if (by_packing.size() >= 2)
        for (auto& [seed, runs] : by_packing) {
            Measurements& p = m.per_packing.emplace_back();
            measure_runs(runs, plan.settings, p);
            m.packing_seeds.push_back(seed);
        }
    for (auto& [seed, runs] : by_packing) pooled.append(std::move(runs));
    measure_runs(pooled, plan.settings, m);
    return m;
}

}  // namespace demlab::reproduce
