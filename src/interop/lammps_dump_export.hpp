#pragma once
// Snapshots as a LAMMPS text dump (the format of `dump custom`, read by read_dump, rerun, OVITO).
#include <ostream>
#include <vector>

#include "interop/snapshot.hpp"

namespace demlab::interop {

/// One frame per snapshot: TIMESTEP = the snapshot's step; the triclinic periodic box
/// (xlo = ylo = 0, xhi = l1, yhi = l2, tilt xy = offset, z in [-0.5, 0.5]) written as LAMMPS
/// bounding-box bounds; ATOMS id type x y z radius and the other per-particle columns. LAMMPS
/// atom ids must be positive, so `id` is the payload's particle id + 1; type is 1; z is 0.
void write_lammps_dump(std::ostream& out, const std::vector<Snapshot>& snapshots);

}  // namespace demlab::interop
