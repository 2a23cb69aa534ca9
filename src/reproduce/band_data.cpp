#include "reproduce/band_data.hpp"

#include "store/payload_reader.hpp"

namespace demlab::reproduce {
namespace {

// The indices of the rows read_strain_profiles keeps.
std::vector<std::size_t> kept_rows(const store::PayloadReader& r) {
    const auto mean = r.read("/profiles/gamma"), stage = r.read("/profiles/stage");
    std::vector<std::size_t> rows;
    double last = 0.0;
    for (std::size_t k = 0; k < mean.data.size() && k < stage.data.size(); ++k) {
        if (stage.data[k] != 0.0) continue;
        if (!rows.empty() && !(mean.data[k] > last)) continue;
        rows.push_back(k);
        last = mean.data[k];
    }
    return rows;
}

std::vector<double> row_of(const store::Array& d, std::size_t k) {
    const std::size_t m = d.dims.size() > 1 ? d.dims[1] : 1;
    return {d.data.begin() + static_cast<std::ptrdiff_t>(k * m),
            d.data.begin() + static_cast<std::ptrdiff_t>((k + 1) * m)};
}

}  // namespace

analysis::StrainProfiles read_strain_profiles(const std::filesystem::path& path) {
    const auto r = store::PayloadReader::open(path);
    const auto g = r.read("/profiles/gamma_measured"), x2 = r.read("/profiles/x2"),
               mean = r.read("/profiles/gamma");
    analysis::StrainProfiles p;
    for (const std::size_t k : kept_rows(r)) {
        p.mean_gamma.push_back(mean.data[k]);
        p.gamma.push_back(row_of(g, k));
    }
    const std::size_t rows = g.dims.at(0), m = g.dims.size() > 1 ? g.dims[1] : 1;
    if (rows > 0 && m > 1) {
        const double* last = &x2.data[(rows - 1) * m];
        p.x2.assign(last, last + m);
        p.l2 = static_cast<double>(m) * (last[1] - last[0]);
    }
    return p;
}

std::vector<std::vector<double>> read_profile_rows(const std::filesystem::path& path,
                                                   const std::string& dataset) {
    const auto r = store::PayloadReader::open(path);
    const auto d = r.read(dataset);
    std::vector<std::vector<double>> out;
    for (const std::size_t k : kept_rows(r)) out.push_back(row_of(d, k));
    return out;
}

}  // namespace demlab::reproduce
