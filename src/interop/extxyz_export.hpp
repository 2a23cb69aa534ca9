#pragma once
// Snapshots as extended XYZ (the XYZ dialect of ASE and OVITO: a Lattice and a Properties
// declaration on each frame's comment line).
#include <ostream>
#include <vector>

#include "interop/snapshot.hpp"

namespace demlab::interop {

/// One frame per snapshot. Lattice = (l1, 0, 0), (offset, l2, 0), (0, 0, 1) with Origin
/// (0, 0, -0.5) and pbc "T T F"; Properties = species:S:1:pos:R:3:radius:R:1:id:I:1 then one
/// entry per further per-particle column (I for integer datasets, R otherwise). Species is "X"
/// (every disk is one kind); ids are the payload's. Frame keys: step, time (the driving measure's
/// value), time_measure ("gamma" or "lambda": which one time is), gamma, lambda, shear.
void write_extxyz(std::ostream& out, const std::vector<Snapshot>& snapshots);

}  // namespace demlab::interop
