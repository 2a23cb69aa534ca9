#pragma once
// PayloadWriter: writes one experiment's HDF5 payload as `<final>.partial`, renamed to `<final>`
// by finalize(). Layout and conventions: docs/payload-format.md.
//
// Crash safety (verified by tests/unit/store/crash_test.cpp): after flush() returns, the rows,
// arrays and attributes written so far are on disk (fsynced) and the partial file stays openable
// even if the process is then killed (SIGKILL) at any point while it goes on appending, or inside
// a later flush: every flush is all-or-nothing (journal_driver.hpp). reopen() with the row counts
// recorded at a flush gives back exactly that flush's data, whichever later flush the kill
// interrupted. Anything written after the last flush may be lost. reopen() throws PartialUnusable
// when it cannot guarantee that (e.g. a kill inside create()).
//
// Thread safety: one writer must not be used by two threads at once, but any number of writers
// (and readers) on different files may run in different threads: every HDF5 call is serialised
// through the module's process-wide lock.

#include <hdf5.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <vector>

namespace demlab::store {

/// Version of the payload layout written by this code (root attribute `format_version`).
inline constexpr std::int64_t kFormatVersion = 1;

/// Provenance written as root attributes when the payload is created.
struct RootInfo {
    std::string spec;          ///< canonical spec as a JSON text (must parse as JSON)
    std::string spec_hash;     ///< hash of the canonical spec (non-empty)
    std::int64_t seed = 0;     ///< random seed of the run
    std::string code_version;  ///< demlab version that wrote the payload (non-empty)
    std::string series;        ///< "I", "II", "III", "IV" (non-empty)
    std::string created_at;    ///< RFC 3339 UTC; empty = now
};

/// Attributes every dataset carries. `description` must not be empty; `units` may be "1" for
/// dimensionless quantities but must not be empty either (say what it is: "1", "D50", "p0", ...).
struct Meta {
    std::string units;
    std::string description;
};

/// Current UTC time as RFC 3339 with seconds ("2026-12-12T08:30:00Z").
std::string utc_now_rfc3339();

class PayloadWriter {
  public:
    /// Creates `final_path + ".partial"` (replacing an old partial) and writes the root
    /// attributes (format_version, complete = 0, spec, spec_hash, seed, code_version, series,
    /// created_at). Throws Error(invalid_argument) for bad `info`, Error(io) when the file
    /// cannot be created.
    static PayloadWriter create(const std::filesystem::path& final_path, const RootInfo& info);

    /// Reopens an existing `final_path + ".partial"` to resume after a checkpoint: every table
    /// named in `row_counts` is truncated to that many rows; tables not named there (created
    /// after the checkpoint) are deleted. Throws PartialUnusable when the file is missing or
    /// unreadable, has another format_version, lacks a listed table, or a table holds fewer rows
    /// than recorded; the caller then restarts the payload from scratch. A journal left by a kill
    /// inside a flush is applied (or discarded) first; a partial marked complete (a kill inside
    /// finalize(), before its rename) is taken and marked incomplete again.
    static PayloadWriter reopen(const std::filesystem::path& final_path,
                                const std::map<std::string, std::int64_t>& row_counts);

    /// Move-only. A moved-from writer may only be destroyed or assigned to.
    PayloadWriter(PayloadWriter&&) noexcept;
    PayloadWriter& operator=(PayloadWriter&&) noexcept;
    PayloadWriter(const PayloadWriter&) = delete;
    PayloadWriter& operator=(const PayloadWriter&) = delete;
    /// Without finalize(): writes buffered rows (best effort) and closes, leaving the partial.
    ~PayloadWriter();

    /// Writes a fixed-size dataset of shape `dims` (row-major, product(dims) == data.size(),
    /// rank >= 1); parent groups are created on demand. Replaces an existing dataset at `path`
    /// (a resumed run writes the same snapshot again). Throws Error(invalid_argument) for an
    /// empty units/description, a shape mismatch, or `path` being an appendable table.
    void write_array(const std::string& path, std::span<const double> data,
                     std::vector<hsize_t> dims, const Meta& meta);
    void write_array(const std::string& path, std::span<const std::int32_t> data,
                     std::vector<hsize_t> dims, const Meta& meta);
    void write_array(const std::string& path, std::span<const std::int64_t> data,
                     std::vector<hsize_t> dims, const Meta& meta);

    /// Small opaque binary data as a 1-D uint8 dataset (read back with PayloadReader::read_blob).
    void write_blob(const std::string& path, std::span<const std::byte> data, const Meta& meta);

    /// Creates an appendable float64 table: rows = output steps, `row_width` columns (slices);
    /// `row_width == 1` gives a 1-D dataset. Chunked, unlimited first dimension. Calling it again
    /// for an existing table of the same width (e.g. after reopen) is a no-op that keeps the rows.
    void create_table(const std::string& path, hsize_t row_width, const Meta& meta);

    /// Appends one row (row.size() must equal the table's row_width). Rows are buffered and
    /// written a chunk at a time; flush() forces them out.
    void append_row(const std::string& path, std::span<const double> row);

    /// Rows appended to the table so far (written or buffered).
    std::int64_t rows(const std::string& path) const;

    /// Row count of every table, keyed by path: what a checkpoint must record for reopen().
    std::map<std::string, std::int64_t> row_counts() const;

    /// Attributes on any existing object ("/" = root); an existing attribute is replaced.
    void set_attribute(const std::string& path, const std::string& name, const std::string& value);
    void set_attribute(const std::string& path, const std::string& name, const char* value);
    void set_attribute(const std::string& path, const std::string& name, double value);
    void set_attribute(const std::string& path, const std::string& name, std::int64_t value);
    void set_attribute(const std::string& path, const std::string& name,
                       const std::vector<double>& value);

    /// Writes buffered rows, flushes HDF5's caches and commits the partial file (journal, fsync):
    /// a kill at any moment leaves either this flush's file or the previous one's. Call it before
    /// writing each checkpoint, then record row_counts() in the checkpoint.
    void flush();

    /// Sets root attributes complete = 1, wall_time_s (s, >= 0), steps (>= 0) and one attribute
    /// per key of `extra_root_attributes` (a JSON object: strings, integers, numbers and arrays
    /// of numbers are stored as such, anything else as its JSON text); closes the file, fsyncs
    /// it, renames `.partial` to the final path and fsyncs the directory. Afterwards the writer
    /// is closed and every other call throws.
    void finalize(double wall_time_s, std::int64_t steps,
                  const nlohmann::json& extra_root_attributes = nlohmann::json::object());

    /// The final path and the partial path (`final + ".partial"`).
    const std::filesystem::path& final_path() const;
    std::filesystem::path partial_path() const;
    bool is_open() const;

  private:
    struct State;
    explicit PayloadWriter(std::unique_ptr<State> state);
    std::unique_ptr<State> state_;
};

/// `final_path + ".partial"`.
std::filesystem::path partial_path_for(const std::filesystem::path& final_path);

/// Every file a run in progress (or one that died) may hold for `final_path`: the partial, its
/// journal and its creation marker. What to delete when a job ends without a payload.
std::vector<std::filesystem::path> partial_files_for(const std::filesystem::path& final_path);

}  // namespace demlab::store
