#include "analysis/in_band_moduli.hpp"

#include <stdexcept>
#include <vector>

#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {
namespace {

struct RegionModuli {
    double G = NAN, B2 = NAN;
};

RegionModuli region_moduli(const std::vector<double>& dgamma, const std::vector<double>& dgamma_pp,
                           double dsigma21) {
    if (dgamma.size() < 3) return {};
    try {
        const LineFit line = fit_line(dgamma, dgamma_pp);
        if (!(std::abs(line.a) > 0.0)) return {};
        const double B2 = dsigma21 / line.a;
        return {-line.b * B2, B2};
    } catch (const FitError&) {
        return {};  // every slice at one dγ: no line
    }
}

}  // namespace

InBandModuli in_band_moduli(std::span<const double> dgamma, std::span<const double> dgamma_pp,
                            double dsigma21, double band_factor) {
    if (dgamma.size() != dgamma_pp.size())
        throw std::invalid_argument("in_band_moduli: dgamma and dgamma_pp differ in length");
    InBandModuli out;
    if (dgamma.empty() || !std::isfinite(dsigma21)) return out;
    // The cell's increment, the mean over the slices (a slice without a value is left out).
    double sum = 0.0;
    int finite = 0;
    for (double g : dgamma)
        if (std::isfinite(g)) sum += g, ++finite;
    if (finite == 0) return out;
    const double mean = sum / finite;
    std::vector<double> core_g, core_pp, flank_g, flank_pp;
    for (std::size_t j = 0; j < dgamma.size(); ++j) {
        if (!std::isfinite(dgamma[j]) || !(dgamma[j] > band_factor * mean) ||
            !std::isfinite(dgamma_pp[j]))
            continue;
        auto& g = dgamma_pp[j] < 0.0 ? core_g : flank_g;
        auto& pp = dgamma_pp[j] < 0.0 ? core_pp : flank_pp;
        g.push_back(dgamma[j]);
        pp.push_back(dgamma_pp[j]);
    }
    out.core_slices = static_cast<int>(core_g.size());
    out.flank_slices = static_cast<int>(flank_g.size());
    const RegionModuli core = region_moduli(core_g, core_pp, dsigma21);
    const RegionModuli flanks = region_moduli(flank_g, flank_pp, dsigma21);
    out.G_core = core.G, out.B2_core = core.B2;
    out.G_flanks = flanks.G, out.B2_flanks = flanks.B2;
    return out;
}

}  // namespace demlab::analysis
