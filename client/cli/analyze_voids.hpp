#pragma once
// `demlab analyze voids FILE.h5... [--figure PREFIX]`: the void cells a run recorded
// (outputs.void_cells), one CSV row per snapshot: graph counts, the area fractions shearing at more
// than 2x and 3x the mean rate, microband spacing and thickness (src/analysis/microbands.hpp).
// With --figure, PREFIX-NNNN.png/.svg draws the cells shaded by their shear ratio (paper Fig.
// micro_bands) with /usr/bin/python3 and matplotlib.
#include <string>
#include <vector>

namespace demlab::client {

struct VoidsOptions {
    std::vector<std::string> files;
    std::string figure;  ///< prefix; empty: no figure
    double grid = 0.25;  ///< D50
    std::string python = "/usr/bin/python3";
};

/// Returns the exit code: 0 done, 1 no void cells in a file, 3 unreadable, 4 figure failed.
int analyze_voids(const VoidsOptions& options);

}  // namespace demlab::client
