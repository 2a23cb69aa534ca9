#pragma once
// `demlab analyze bands FILE.h5 [options]`: Series I shear bands from the recorded strain profiles
// (src/analysis/shear_bands.hpp), as CSV:
//   --table tracks   (default) one row per band track: first/last active, persistent, thickness
//   --table windows  one row per band and window: position, thickness, peak ratio
//   --table loops    phase-plane loops γ−γref, γ′−γ′ref across each persistent band, at
//                    --reference and every --every after it (paper Fig. phase_plane_band)
#include <string>

#include "analysis/shear_bands.hpp"

namespace demlab::client {

struct BandsOptions {
    std::string file;
    std::string table = "tracks";
    analysis::BandOptions bands;
    double reference = 0.0;  ///< γ̄ of the loops' reference row
    double every = 0.005;    ///< γ̄ between loops
};

/// Returns the exit code: 0 done, 1 refused by the analysis, 3 unreadable.
int analyze_bands(const BandsOptions& options);

}  // namespace demlab::client
