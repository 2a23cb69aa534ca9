#pragma once
// Contacts per particle from a snapshot's geometry: with linear springs and no cohesion two disks
// touch exactly when they overlap, so the positions and radii alone give each particle's contact
// count (rattlers: fewer than 2, excluded from rotation statistics, paper §5.5 as issue 25 asks).

#include <span>
#include <vector>

namespace demlab::analysis {

/// The periodic cell of a snapshot: basis (l1, 0) and (offset, l2) (offset = shear × l2).
struct SnapshotCell {
    double l1 = 0.0, l2 = 0.0, offset = 0.0;
};

/// Number of overlapping neighbours (r_i + r_j > distance, nearest periodic image) of every
/// particle. O(N) with a grid in the cell's reduced coordinates. Throws std::invalid_argument
/// when the sizes differ, the cell is degenerate, or it is less than twice the largest contact
/// distance across (the nearest image is then not the only one that can touch).
std::vector<int> contact_counts(std::span<const double> x, std::span<const double> y,
                                std::span<const double> r, const SnapshotCell& cell);

}  // namespace demlab::analysis
