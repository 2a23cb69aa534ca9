#include "cli/analyze_bands.hpp"

#include <cstdio>
#include <iostream>
#include <numeric>
#include <stdexcept>

#include "reproduce/band_data.hpp"
#include "store/error.hpp"

namespace demlab::client {
namespace {

std::size_t row_near(const std::vector<double>& mean, double g) {
    std::size_t best = 0;
    for (std::size_t k = 1; k < mean.size(); ++k)
        if (std::abs(mean[k] - g) < std::abs(mean[best] - g)) best = k;
    return best;
}

void print_tracks(const analysis::BandAnalysis& a) {
    std::cout << "track,first_active,last_active,windows_active,windows,persistent,"
                 "persistent_since,position_last_d50,thickness_mean_d50,thickness_last_d50\n";
    for (std::size_t t = 0; t < a.tracks.size(); ++t) {
        const auto& k = a.tracks[t];
        const double mean_t = std::accumulate(k.thicknesses.begin(), k.thicknesses.end(), 0.0) /
                              static_cast<double>(k.thicknesses.size());
        std::printf("%zu,%.5g,%.5g,%zu,%zu,%d,%s,%.3f,%.3f,%.3f\n", t, k.first_active,
                    k.last_active, k.windows.size(), a.windows.size(), k.persistent ? 1 : 0,
                    k.persistent ? std::to_string(k.persistent_since).c_str() : "",
                    k.positions.back(), mean_t, k.thicknesses.back());
    }
}

void print_windows(const analysis::BandAnalysis& a) {
    std::cout
        << "gamma_start,gamma_end,track,position_d50,thickness_d50,peak_ratio,width_above_d50\n";
    for (const auto& w : a.windows)
        for (const auto& b : w.bands)
            std::printf("%.5g,%.5g,%d,%.3f,%.3f,%.3f,%.3f\n", w.gamma_start, w.gamma_end, b.track,
                        b.position, b.thickness, b.peak_ratio, b.width_above);
}

void print_loops(const analysis::StrainProfiles& p, const analysis::BandAnalysis& a,
                 const BandsOptions& o) {
    std::cout << "track,gamma_reference,gamma,x2_d50,dgamma,dgamma_p_per_d50\n";
    const std::size_t ref = row_near(p.mean_gamma, o.reference);
    for (std::size_t t = 0; t < a.tracks.size(); ++t) {
        const auto& k = a.tracks[t];
        if (!k.persistent) continue;
        for (double g = p.mean_gamma[ref] + o.every; g <= p.mean_gamma.back() + 1e-12;
             g += o.every) {
            const std::size_t row = row_near(p.mean_gamma, g);
            for (const auto& q :
                 analysis::phase_loop(p, ref, row, k.positions.back(), 1.5 * k.thicknesses.back()))
                std::printf("%zu,%.5g,%.5g,%.3f,%.6g,%.6g\n", t, p.mean_gamma[ref],
                            p.mean_gamma[row], q.x2, q.dgamma, q.dgamma_p);
        }
    }
}

}  // namespace

int analyze_bands(const BandsOptions& o) {
    try {
        const analysis::StrainProfiles p = reproduce::read_strain_profiles(o.file);
        const analysis::BandAnalysis a = analysis::find_bands(p, o.bands);
        if (o.table == "windows")
            print_windows(a);
        else if (o.table == "loops")
            print_loops(p, a, o);
        else
            print_tracks(a);
        std::size_t persistent = 0;
        for (const auto& t : a.tracks) persistent += t.persistent ? 1 : 0;
        std::cerr << "demlab analyze bands: " << a.windows.size() << " windows of dgamma "
                  << o.bands.window << ", " << a.tracks.size() << " band tracks (" << persistent
                  << " persistent), " << p.x2.size() << " slices of " << p.l2 / p.x2.size()
                  << " D50\n";
        return 0;
    } catch (const store::Error& e) {
        std::cerr << "demlab analyze bands: " << e.what() << "\n";
        return 3;
    } catch (const std::invalid_argument& e) {
        std::cerr << "demlab analyze bands: " << o.file << ": " << e.what() << "\n";
        return 1;
    }
}

}  // namespace demlab::client
