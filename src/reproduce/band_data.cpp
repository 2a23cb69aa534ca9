#include "reproduce/band_data.hpp"

#include "store/payload_reader.hpp"

namespace demlab::reproduce {

analysis::StrainProfiles read_strain_profiles(const std::filesystem::path& path) {
    const auto r = store::PayloadReader::open(path);
    const auto g = r.read("/profiles/gamma_measured"), x2 = r.read("/profiles/x2"),
               mean = r.read("/profiles/gamma"), stage = r.read("/profiles/stage");
    analysis::StrainProfiles p;
    const std::size_t rows = g.dims.at(0), m = g.dims.size() > 1 ? g.dims[1] : 1;
    for (std::size_t k = 0; k < rows; ++k) {
        if (stage.data[k] != 0.0) continue;
        if (!p.mean_gamma.empty() && !(mean.data[k] > p.mean_gamma.back())) continue;
        p.mean_gamma.push_back(mean.data[k]);
        p.gamma.emplace_back(g.data.begin() + static_cast<std::ptrdiff_t>(k * m),
                             g.data.begin() + static_cast<std::ptrdiff_t>((k + 1) * m));
    }
    if (rows > 0 && m > 1) {
        const double* last = &x2.data[(rows - 1) * m];
        p.x2.assign(last, last + m);
        p.l2 = static_cast<double>(m) * (last[1] - last[0]);
    }
    return p;
}

}  // namespace demlab::reproduce
