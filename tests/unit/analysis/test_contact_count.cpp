// Contact counts from a snapshot's geometry: a square lattice in a sheared periodic cell, where
// every disk touches four neighbours (across both seams too), and one shrunken disk is a rattler.
#include <gtest/gtest.h>

#include <numeric>

#include "analysis/contact_count.hpp"

namespace demlab::analysis {
namespace {

struct Lattice {
    std::vector<double> x, y, r;
    SnapshotCell cell;
};

// n1 × n2 disks at unit spacing in reduced coordinates of a cell sheared by `offset`.
Lattice lattice(int n1, int n2, double offset, double radius) {
    Lattice l;
    l.cell = {static_cast<double>(n1), static_cast<double>(n2), offset};
    for (int j = 0; j < n2; ++j)
        for (int i = 0; i < n1; ++i) {
            const double s = (i + 0.5) / n1, t = (j + 0.5) / n2;
            l.x.push_back(s * l.cell.l1 + t * offset);
            l.y.push_back(t * l.cell.l2);
            l.r.push_back(radius);
        }
    return l;
}

TEST(ContactCount, ASquareLatticeInAShearedCellHasFourContactsEach) {
    // Rows are 0.3/8 apart in x: neighbours along x2 are 1.0007 away, diagonals 1.41.
    Lattice l = lattice(6, 8, 0.3, 0.505);
    const auto c = contact_counts(l.x, l.y, l.r, l.cell);
    for (std::size_t i = 0; i < c.size(); ++i) EXPECT_EQ(c[i], 4) << "disk " << i;
    // Just apart: no contacts at all.
    std::fill(l.r.begin(), l.r.end(), 0.499);
    const auto none = contact_counts(l.x, l.y, l.r, l.cell);
    EXPECT_EQ(std::accumulate(none.begin(), none.end(), 0), 0);
}

TEST(ContactCount, AShrunkenDiskIsARattlerAndItsNeighboursLoseOne) {
    Lattice l = lattice(6, 8, -0.4, 0.505);
    const std::size_t corner = 0;  // on both seams: its neighbours wrap around
    l.r[corner] = 0.3;
    const auto c = contact_counts(l.x, l.y, l.r, l.cell);
    EXPECT_EQ(c[corner], 0);
    const std::size_t n1 = 6;
    for (const std::size_t k : {std::size_t{1}, n1 - 1, n1, 7 * n1}) EXPECT_EQ(c[k], 3) << k;
    EXPECT_EQ(std::accumulate(c.begin(), c.end(), 0), 4 * 48 - 2 * 4);
    // Wrapped coordinates name the same disks: shifting one by a lattice vector changes nothing.
    l.x[5] += l.cell.l1;
    l.y[9] -= l.cell.l2, l.x[9] -= l.cell.offset;
    EXPECT_EQ(contact_counts(l.x, l.y, l.r, l.cell), c);
}

TEST(ContactCount, RefusesMismatchedSizesAndTooSmallACell) {
    Lattice l = lattice(6, 8, 0.0, 0.505);
    l.r.pop_back();
    EXPECT_THROW(contact_counts(l.x, l.y, l.r, l.cell), std::invalid_argument);
    Lattice tiny = lattice(1, 8, 0.0, 0.505);
    EXPECT_THROW(contact_counts(tiny.x, tiny.y, tiny.r, tiny.cell), std::invalid_argument);
    // Three across is small enough for one bin, and still right.
    Lattice narrow = lattice(3, 8, 0.2, 0.505);
    for (const int c : contact_counts(narrow.x, narrow.y, narrow.r, narrow.cell)) EXPECT_EQ(c, 4);
}

}  // namespace
}  // namespace demlab::analysis
