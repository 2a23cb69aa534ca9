#pragma once
// PayloadReader: read-only access to a payload written by PayloadWriter (complete or partial).
// Object paths given to it are validated (see object_path.hpp) and must name a dataset of the
// file's own listing, so user-supplied paths cannot reach anything else.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace demlab::store {

/// One dataset of a payload.
struct DatasetInfo {
    std::string path;           ///< "/profiles/sigma21"
    std::vector<hsize_t> dims;  ///< current shape (rows first)
    std::string dtype;          ///< "float64", "int32", "int64", "uint8", ...
    std::string units;          ///< the dataset's `units` attribute ("" if missing)
    std::string description;    ///< the dataset's `description` attribute ("" if missing)
    bool appendable = false;    ///< a table (unlimited first dimension)
};

/// Numeric data converted to float64, row-major.
struct Array {
    std::vector<hsize_t> dims;
    std::vector<double> data;
};

/// "to the end of the dimension" for read_slice.
inline constexpr std::int64_t kToEnd = std::numeric_limits<std::int64_t>::max();

class PayloadReader {
  public:
    /// Opens `path` read-only. Throws Error(io) when the file cannot be opened, Error(format)
    /// when it is not HDF5, and Error(format_version) when `format_version` is missing or not
    /// kFormatVersion ("payload format_version 7 is not supported by this demlab (supports 1)").
    static PayloadReader open(const std::filesystem::path& path);

    PayloadReader(PayloadReader&&) noexcept;
    PayloadReader& operator=(PayloadReader&&) noexcept;
    ~PayloadReader();

    /// Whether the root attribute `complete` is 1 (finalize() ran).
    bool complete() const;

    /// Every root attribute (strings, integers, numbers, arrays of numbers).
    nlohmann::json root_attributes() const;

    /// Every attribute of a dataset or group ("/" = root). Throws bad_path / not_found.
    nlohmann::json attributes(const std::string& path) const;

    /// The string attribute `name` of `path`. Throws not_found when absent, format when not a
    /// string.
    std::string string_attribute(const std::string& path, const std::string& name) const;

    /// Every dataset, sorted by path (computed once at open).
    const std::vector<DatasetInfo>& list() const;

    /// True when `path` is a valid object path naming a dataset in list(); false otherwise
    /// (including for paths with characters outside [A-Za-z0-9_./-] or ".." components).
    bool has_dataset(const std::string& path) const;

    /// The dataset's metadata. Throws Error(bad_path) / Error(not_found).
    const DatasetInfo& info(const std::string& path) const;

    /// The whole dataset as float64. Throws bad_path / not_found, format for non-numeric data.
    Array read(const std::string& path) const;

    /// Half-open ranges [row_begin, row_end) x [col_begin, col_end) of the first two dimensions
    /// (further dimensions are read whole). Ends beyond the extent (e.g. kToEnd) are clamped to
    /// it; begins must be >= 0 and <= the extent (begin == end gives an empty slice). A 1-D
    /// dataset has a single column: col_begin must be 0. Throws Error(bad_slice) otherwise,
    /// naming the range and the dataset's shape.
    Array read_slice(const std::string& path, std::int64_t row_begin, std::int64_t row_end,
                     std::int64_t col_begin = 0, std::int64_t col_end = kToEnd) const;

    /// A uint8 dataset as bytes (written with PayloadWriter::write_blob).
    std::vector<std::byte> read_blob(const std::string& path) const;

    const std::filesystem::path& path() const;

  private:
    struct State;
    explicit PayloadReader(std::unique_ptr<State> state);
    std::unique_ptr<State> state_;
};

}  // namespace demlab::store
