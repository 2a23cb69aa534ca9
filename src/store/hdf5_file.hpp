#pragma once
// File-level HDF5 helpers shared by PayloadWriter and PayloadReader (internal to the module).
// Callers must hold Hdf5Lock.

#include <string>
#include <vector>

#include "store/hdf5_handle.hpp"

namespace demlab::store::detail {

/// File access properties of every payload: pinned on-disk format (HDF5 1.10), a metadata cache
/// that writes nothing between flushes and the journalled driver that makes each flush atomic
/// (see payload-format.md, crash safety).
/// `clear_status_flags`: open a file whose writer was killed (resume only).
PlistHandle payload_fapl(const Hdf5Context& ctx, bool clear_status_flags = false);

/// File creation properties: no free-space reuse. Space freed while writing is never handed out
/// again, so nothing written after a flush can land on bytes the flushed file still refers to.
PlistHandle payload_fcpl(const Hdf5Context& ctx);

/// Link creation properties that create missing parent groups.
PlistHandle intermediate_groups_lcpl(const Hdf5Context& ctx);

/// Whether every component of the normalised `path` exists as a link below `file`.
bool link_exists(hid_t file, const std::string& path, const Hdf5Context& ctx);

/// H5I_GROUP, H5I_DATASET, ... of an existing object.
H5I_type_t object_type(hid_t file, const std::string& path, const Hdf5Context& ctx);

struct RawDatasetInfo {
    std::string path;
    std::vector<hsize_t> dims;
    bool appendable = false;  ///< first dimension unlimited (a table)
    std::string dtype;
};

/// Every dataset reachable through hard links (soft and external links are not followed), sorted
/// by path.
std::vector<RawDatasetInfo> list_datasets(hid_t file, const Hdf5Context& ctx);

/// Rows per chunk of a chunked dataset.
hsize_t chunk_rows_of(hid_t dataset, const Hdf5Context& ctx);

/// Reads a float64 dataset block by block and discards the data (detects damaged chunk indexes).
void verify_readable(hid_t dataset, const Hdf5Context& ctx);

}  // namespace demlab::store::detail
