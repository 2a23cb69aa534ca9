#pragma once
// Void cells of a periodic 2D packing (Kuhn 1999; METHOD §3) and their average displacement
// gradient by Green's theorem.
//
// The contact graph (centres joined by force-carrying contacts) is planar for disks with small
// overlaps; with periodic boundaries it lies on a torus. Vertices of degree <= 1 (rattlers,
// dangling chains) bound no cell and are pruned repeatedly. The faces of what remains, found by
// a half-edge walk (leave each vertex along the edge next clockwise from the one arrived by, so
// that every face is traced counter-clockwise), are the void cells: V - E + F = 0 on the torus.
//
// Each face is built in unwrapped coordinates: its vertices are particle positions plus lattice
// vectors R accumulated from the contacts' image shifts. A vertex that is the image x + R of
// particle x moves by u + G R, where G is the cell's own displacement gradient over the same
// increment. With that rule the area-weighted sum of the cells' gradients is G times the cell area
// for any displacement field (the boundary terms of neighbouring cells cancel), which the tests
// check.

#include <Eigen/Core>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace demlab::analysis {

/// Refused input; the message names the field (e.g. "contacts[3].j").
class VoidCellError : public std::invalid_argument {
  public:
    using std::invalid_argument::invalid_argument;
};

/// The periodic lattice with basis a1 = (l1, 0), a2 = (offset, l2) (Lees–Edwards offset).
struct PeriodicLattice {
    double l1 = 1.0;
    double l2 = 1.0;
    double offset = 0.0;
    Eigen::Vector2d vector(int n1, int n2) const { return {n1 * l1 + n2 * offset, n2 * l2}; }
};

/// A contact of particle i with the image x_j + shift1 a1 + shift2 a2 of particle j.
struct GraphContact {
    std::int32_t i = 0;
    std::int32_t j = 0;
    std::int32_t shift1 = 0;
    std::int32_t shift2 = 0;
};

struct VoidCellInput {
    PeriodicLattice lattice;
    /// Particle positions, any fixed representative of each (wrapped or unwrapped): image shifts
    /// and displacements must refer to the same representative.
    std::vector<Eigen::Vector2d> positions;
    std::vector<GraphContact> contacts;
    /// Displacement increment (or velocity) of each particle.
    std::vector<Eigen::Vector2d> displacements;
    /// The cell's displacement gradient increment (or velocity gradient): image x + R moves by
    /// u + G R.
    Eigen::Matrix2d cell_gradient = Eigen::Matrix2d::Zero();
};

struct VoidCell {
    int valence = 0;           ///< edges of the polygon (= particles around it, with repeats)
    double area = 0.0;         ///< D50² (> 0: counter-clockwise)
    Eigen::Vector2d centroid;  ///< wrapped into the cell: 0 <= s1, s2 < 1 in lattice coordinates
    Eigen::Matrix2d gradient;  ///< average ∂u_i/∂x_j over the polygon, (i, j) = (row, column)
    std::vector<std::int32_t> particles;  ///< counter-clockwise, the first one not repeated
};

struct VoidCellGraph {
    std::int64_t vertices = 0;  ///< V after pruning
    std::int64_t edges = 0;     ///< E after pruning
    std::int64_t pruned_vertices = 0;
    std::int64_t pruned_edges = 0;
    /// Faces whose boundary winds around the torus or encloses no area (not discs): none in a
    /// connected, dense packing; they are not reported as cells and make F = E - V fail.
    std::int64_t non_disc_faces = 0;
    std::vector<VoidCell> cells;  ///< F = cells.size()
};

/// Builds the void cells. Throws VoidCellError for a non-positive or non-finite l1 or l2, a
/// non-finite offset, position, displacement or gradient, sizes of positions and displacements
/// that differ, a contact index out of range, or a contact of a particle with itself (zero shift).
/// Duplicate contacts (the same pair and image, in either direction) count once.
VoidCellGraph build_void_cells(const VoidCellInput& input);

/// Lattice shift (n1, n2) such that x_j + n1 a1 + n2 a2 - x_i is the given branch vector d
/// (rounded to the nearest integers).
std::pair<int, int> image_shift(const PeriodicLattice& lattice, const Eigen::Vector2d& xi,
                                const Eigen::Vector2d& xj, const Eigen::Vector2d& d);

}  // namespace demlab::analysis
