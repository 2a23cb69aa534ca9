#pragma once
// Snapshots as VTK XML files, which ParaView and VTK open natively as a particle time series: a
// PolyData point cloud per snapshot, a periodic-cell outline per snapshot, and a .pvd collection
// for each that gives every file its time. Arrays are inline base64 binary (the default: exact,
// and 1.02 MB instead of 1.55 MB for a 10,020-disk snapshot) or ASCII. Layout: docs/interop.md.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "interop/snapshot.hpp"
#include "store/payload_reader.hpp"

namespace demlab::interop {

/// How the point and cell arrays are written; field data (one tuple each) is always ASCII.
enum class VtkEncoding { binary, ascii };

/// A file of the vtk export.
struct VtkFile {
    std::filesystem::path name;  ///< file name inside the export directory
    std::string text;
};

/// snapshot_NNNN.vtp: one point (x, y, 0) and one vertex cell per particle; point data `id`,
/// `radius` (the payload's r, the active scalars) and every other per-particle dataset but x and
/// y, each in its stored type; field data `l1`, `l2`, `offset`, `shear`, `gamma`, `lambda`,
/// `step`, `snapshot` (the index), `TimeValue` (the driving measure: Snapshot::time()),
/// `time_measure` and `units` (strings; "name [units]" per point-data array).
std::string vtp_document(const Snapshot& snapshot, VtkEncoding encoding = VtkEncoding::binary);

/// cell_NNNN.vtp: the periodic cell, corners (0, 0), (l1, 0), (l1 + offset, l2), (offset, l2),
/// as one closed polyline.
std::string cell_vtp_document(const Snapshot& snapshot, VtkEncoding encoding = VtkEncoding::binary);

/// A VTK Collection (.pvd) of `files`, the DataSet of file k at timestep `times[k]`.
std::string pvd_document(const std::vector<std::string>& files, const std::vector<double>& times);

/// The files of the export: snapshot_NNNN.vtp and cell_NNNN.vtp per snapshot (all, or only
/// `snapshot`), particles.pvd and cell.pvd (timestep = the driving measure). Throws ExportError
/// when the payload has no snapshots or not `snapshot`, or a snapshot lacks its cell attributes.
std::vector<VtkFile> vtk_files(const store::PayloadReader& reader, std::optional<int> snapshot,
                               VtkEncoding encoding = VtkEncoding::binary);

}  // namespace demlab::interop
