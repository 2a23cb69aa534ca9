#pragma once
// Tables of a payload as CSV files in one directory (layout: docs/interop.md).
#include <filesystem>
#include <optional>
#include <vector>

#include "store/payload_reader.hpp"

namespace demlab::interop {

/// A CSV text with a header of "name [units]" (see docs/interop.md).
struct CsvFile {
    std::filesystem::path name;  ///< file name inside the export directory
    std::string text;
};

/// timeseries.csv (one column per /timeseries dataset, a row per output step), profiles.csv
/// (the 1-D /profiles tables: step, gamma, ...), profile_<name>.csv per 2-D profile (row x slice)
/// and snapshot_NNNN.csv per snapshot (all, or only `snapshot`, which must exist: ExportError).
/// Files whose group the payload lacks are not produced.
std::vector<CsvFile> csv_files(const store::PayloadReader& reader, std::optional<int> snapshot);

}  // namespace demlab::interop
