#pragma once
// `demlab export`: a payload to the format of another tool (docs/interop.md). The CLI parses the
// options; everything else (checks, defaults, writing) is here so tests can call it directly.
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "interop/export_error.hpp"

namespace demlab::interop {

enum class Format { lammps_dump, xyz, xdmf, csv, vtk };

/// The --format values, in the order help and errors list them.
const std::vector<std::string>& format_names();

/// The Format called `name`; throws ExportError naming --format and the allowed values.
Format parse_format(std::string_view name);

struct ExportRequest {
    std::filesystem::path payload;  ///< the HDF5 payload (complete or partial)
    Format format = Format::csv;
    std::filesystem::path out;    ///< empty: default_output(payload, format)
    std::optional<int> snapshot;  ///< only this snapshot (all when empty)
    bool ascii = false;           ///< vtk only: ASCII arrays instead of base64 binary
};

/// Where the export goes without -o: next to the payload, `<stem>.dump`, `<stem>.xyz`,
/// `<stem>.xdmf`, or the directory `<stem>_csv` (csv) or `<stem>_vtk` (vtk).
std::filesystem::path default_output(const std::filesystem::path& payload, Format format);

/// Writes the export (each file atomically) and returns the files written. Throws ExportError
/// for a request the payload cannot satisfy (no snapshots for a snapshot format, --snapshot not
/// in the payload) before writing anything; store::Error when the payload cannot be read.
std::vector<std::filesystem::path> export_payload(const ExportRequest& request);

}  // namespace demlab::interop
