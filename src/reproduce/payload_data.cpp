#include "reproduce/payload_data.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "analysis/contact_count.hpp"
#include "analysis/moduli_fit.hpp"
#include "protocol/loading.hpp"
#include "store/payload_reader.hpp"

namespace demlab::reproduce {

PayloadData read_payload(const std::filesystem::path& path) {
    const auto r = store::PayloadReader::open(path);
    if (!r.complete()) throw std::runtime_error(path.string() + ": incomplete payload");
    PayloadData d;
    d.spec = nlohmann::json::parse(r.string_attribute("/", "spec"));
    d.summary = nlohmann::json::parse(r.string_attribute("/", "summary"));
    d.gamma = r.read("/timeseries/gamma").data;
    d.sigma21 = r.read("/timeseries/sigma21").data;
    d.volumetric_strain = r.read("/timeseries/volumetric_strain").data;
    // Contacts only feed Series III's rotation statistics: other series' snapshots (Series I's
    // void-cell ones) are not read for them.
    const bool count_contacts = d.spec.value("series", "") == "III";
    for (const auto& info : r.list()) {  // /snapshots/NNNN/rotation, NNNN in order
        const std::string tail = "/rotation";
        if (info.path.rfind("/snapshots/", 0) != 0 || info.path.size() <= tail.size() ||
            info.path.compare(info.path.size() - tail.size(), tail.size(), tail) != 0)
            continue;
        const std::string group = info.path.substr(0, info.path.size() - tail.size());
        if (group.find('/', 11) != std::string::npos) continue;  // not a snapshot's own dataset
        const auto a = r.attributes(group);
        Snapshot s{a.at("lambda").get<double>(),
                   a.at("l2").get<double>(),
                   r.read(group + "/y").data,
                   r.read(info.path).data,
                   {}};
        if (count_contacts) {
            const analysis::SnapshotCell cell{a.at("l1").get<double>(), s.l2,
                                              a.at("offset").get<double>()};
            s.contacts = analysis::contact_counts(r.read(group + "/x").data, s.y,
                                                  r.read(group + "/r").data, cell);
        }
        d.snapshots.push_back(std::move(s));
    }
    if (!r.has_dataset("/profiles/gamma_imposed")) return d;
    d.profile_lambda = r.read("/profiles/lambda").data;
    const auto g = r.read("/profiles/gamma_imposed"), gp = r.read("/profiles/gamma_p_imposed"),
               gpp = r.read("/profiles/gamma_pp_imposed"), s = r.read("/profiles/sigma21_strip"),
               dil = r.read("/profiles/dilation_measured");
    const std::size_t rows = g.dims.at(0), cols = g.dims.size() > 1 ? g.dims[1] : 1;
    d.slices.resize(cols);
    for (std::size_t j = 0; j < cols; ++j)
        for (std::size_t k = 0; k < rows; ++k) {
            const std::size_t at = k * cols + j;
            SliceHistory& h = d.slices[j];
            h.gamma.push_back(g.data[at]);
            h.gamma_p.push_back(gp.data[at]);
            h.gamma_pp.push_back(gpp.data[at]);
            h.sigma21.push_back(s.data[at]);
            h.dilation.push_back(dil.data[at]);
        }
    return d;
}

analysis::IncrementSample imposed_increment(const nlohmann::json& spec,
                                            const nlohmann::json& summary) {
    const auto& loading = spec.at("loading");
    const auto& inc = loading.at("increment");
    protocol::LoadingParams p;
    p.series = protocol::Series::IV;
    p.condition = loading.at("condition").get<int>();
    p.size = inc.value("size", 0.0);
    p.sign = inc.value("sign", 1);
    p.gradient_ratio = inc.value("gradient_ratio", 0.4);
    analysis::IncrementSample x;
    x.gamma_o = loading.at("gamma_o").get<double>();
    x.condition = loading.at("condition").get<int>();
    x.dsigma21 = summary.at("dsigma21").get<double>();
    x.hold = inc.value("hold", false);
    x.uniform_control = inc.value("uniform_control", false);
    x.seed = spec.value("seed", 0LL);
    if (x.condition < 1 || x.condition > 5) return x;  // incremental_moduli names it
    const protocol::ReadingIncrement r = protocol::reading_increment(p);
    x.dgamma = r.dgamma, x.dgamma_p = r.dgamma_p, x.dgamma_pp = r.dgamma_pp;
    return x;
}

double windowed_slope(const std::vector<double>& x, const std::vector<double>& y, double centre,
                      double half_width, std::size_t min_points) {
    std::vector<double> xs, ys;
    for (std::size_t i = 0; i < x.size() && i < y.size(); ++i)
        if (std::abs(x[i] - centre) <= half_width) xs.push_back(x[i]), ys.push_back(y[i]);
    if (xs.size() < std::max<std::size_t>(min_points, 3))
        return std::numeric_limits<double>::quiet_NaN();
    try {
        return analysis::fit_line(xs, ys).b;
    } catch (const analysis::FitError&) {
        return std::numeric_limits<double>::quiet_NaN();
    }
}

double initial_slope(const std::vector<double>& x, const std::vector<double>& y, double x_limit) {
    return windowed_slope(x, y, 0.0, x_limit * (1 + 1e-9), 3);
}

}  // namespace demlab::reproduce
