#pragma once
// An XDMF 3 sidecar: XML that points into the payload's HDF5 datasets, so ParaView (and other
// XDMF readers) open the payload without converting it. Layout: docs/interop.md.
#include <string>
#include <vector>

#include "store/payload_reader.hpp"

namespace demlab::interop {

/// The XDMF document for `reader`'s payload. `h5_reference` is how the document names the HDF5
/// file (a path relative to the .xdmf file's directory). Grids: "profiles" (2DCoRectMesh of
/// output row x slice, one node attribute per 2-D /profiles dataset), when there are 2-D
/// profiles; "snapshots", a temporal collection of Polyvertex point clouds, one per index in
/// `snapshots` (Time = the driving measure, time_measure(): lambda for Series III, else gamma;
/// Information elements time_measure, step, gamma, lambda), with every per-particle dataset as a
/// node attribute.
std::string xdmf_document(const store::PayloadReader& reader, const std::string& h5_reference,
                          const std::vector<int>& snapshots);

}  // namespace demlab::interop
