#include "store/payload_writer.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <functional>
#include <numeric>

#include "store/atomic_file.hpp"
#include "store/error.hpp"
#include "store/hdf5_attributes.hpp"
#include "store/hdf5_file.hpp"
#include "store/hdf5_handle.hpp"
#include "store/journal_driver.hpp"
#include "store/object_path.hpp"

namespace demlab::store {
using namespace detail;  // module-internal helpers

namespace {

// About 16 KiB of float64 per chunk: small files for short runs, few index entries for long ones.
constexpr hsize_t kChunkValues = 2048;
constexpr hsize_t kMinChunkRows = 8;

// Root attributes the writer owns; finalize() refuses to let extra attributes overwrite them.
const char* const kReservedRootAttributes[] = {
    "format_version", "complete", "spec",       "spec_hash",   "seed",
    "code_version",   "series",   "created_at", "wall_time_s", "steps"};

void require(bool ok, const std::string& message) {
    if (!ok) throw Error(codes::invalid_argument, message);
}

void validate_attribute_name(const std::string& name) {
    require(!name.empty() && name.size() <= 64 &&
                std::all_of(name.begin(), name.end(),
                            [](char c) {
                                return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') ||
                                       (c >= '0' && c <= '9') || c == '_';
                            }),
            "attribute name '" + name + "' is invalid (1..64 characters of A-Z a-z 0-9 _)");
}

// "<partial>.flushing" exists while create() makes a new partial file: until its first commit
// the file has no earlier state that the journal could keep (journal_driver.hpp), so a kill
// there can leave it torn, and HDF5 1.10 may crash (not just fail) reading a torn file; reopen()
// refuses a partial with the marker without opening it. Flushes, reopen and close need no
// marker: the journalled driver makes each of them all-or-nothing.
class FlushMarker {
  public:
    explicit FlushMarker(const std::filesystem::path& partial) : path_(marker_path(partial)) {
        const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
        if (fd < 0) {
            throw Error(codes::io, "cannot create " + path_.string() + ": " + std::strerror(errno));
        }
        ::close(fd);
        const auto dir = path_.parent_path();
        fsync_directory(dir.empty() ? std::filesystem::path(".") : dir);  // before any write
    }
    FlushMarker(const FlushMarker&) = delete;
    FlushMarker& operator=(const FlushMarker&) = delete;
    /// Call once the partial file is consistent on disk again (after its fsync).
    void clear() {
        if (::unlink(path_.c_str()) != 0 && errno != ENOENT) {
            throw Error(codes::io, "cannot remove " + path_.string() + ": " + std::strerror(errno));
        }
    }
    static std::filesystem::path marker_path(const std::filesystem::path& partial) {
        std::filesystem::path p = partial;
        p += ".flushing";
        return p;
    }

  private:
    std::filesystem::path path_;
};

void remove_or_throw(const std::filesystem::path& path) {
    if (::unlink(path.c_str()) != 0 && errno != ENOENT) {
        throw Error(codes::io, "cannot remove " + path.string() + ": " + std::strerror(errno));
    }
}

}  // namespace

std::filesystem::path partial_path_for(const std::filesystem::path& final_path) {
    std::filesystem::path p = final_path;
    p += ".partial";
    return p;
}

std::vector<std::filesystem::path> partial_files_for(const std::filesystem::path& final_path) {
    const auto partial = partial_path_for(final_path);
    return {partial, journal_path_for(partial), FlushMarker::marker_path(partial)};
}

std::string utc_now_rfc3339() {
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

struct PayloadWriter::State {
    struct Table {
        DatasetHandle dataset;
        hsize_t width = 1;
        int rank = 1;
        hsize_t chunk_rows = kMinChunkRows;
        hsize_t rows_on_disk = 0;
        std::vector<double> buffer;  // rows not yet written, row-major
    };

    std::filesystem::path final_path;
    std::filesystem::path partial_path;
    FileHandle file;
    std::map<std::string, Table> tables;

    Hdf5Context ctx(const std::string& object = "") const {
        return {partial_path.string(), object};
    }

    void require_open() const {
        if (!file.valid()) {
            throw Error(codes::invalid_argument,
                        "payload writer for " + final_path.string() + " is closed");
        }
    }

    bool exists(const std::string& path) const { return link_exists(file.get(), path, ctx(path)); }

    Table& table(const std::string& path) {
        auto it = tables.find(path);
        require(it != tables.end(), "no appendable table '" + path + "' in " +
                                        partial_path.string() + " (create_table first)");
        return it->second;
    }

    void write_units_description(hid_t obj, const std::string& path, const Meta& meta) {
        detail::write_attribute(obj, "units", meta.units, ctx(path));
        detail::write_attribute(obj, "description", meta.description, ctx(path));
    }

    void write_dataset(const std::string& raw_path, const void* data, std::size_t count,
                       const std::vector<hsize_t>& dims, hid_t file_type, hid_t mem_type,
                       const Meta& meta) {
        require_open();
        const std::string path = normalize_object_path(raw_path);
        require(!meta.description.empty(), "dataset " + path + ": description must not be empty");
        require(!meta.units.empty(),
                "dataset " + path + ": units must not be empty (\"1\" = none)");
        require(!dims.empty(), "dataset " + path + ": dims must have rank >= 1");
        const hsize_t product =
            std::accumulate(dims.begin(), dims.end(), hsize_t{1}, std::multiplies<>());
        require(product == count, "dataset " + path + ": dims give " + std::to_string(product) +
                                      " elements but data has " + std::to_string(count));
        require(!tables.contains(path), "dataset " + path + " is an appendable table");
        Hdf5Lock lock;
        if (exists(path)) {
            require(object_type(file.get(), path, ctx(path)) == H5I_DATASET,
                    path + " exists and is not a dataset");
            check_status(H5Ldelete(file.get(), path.c_str(), H5P_DEFAULT), "H5Ldelete", ctx(path));
        }
        DataspaceHandle space(
            check_id(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr),
                     "H5Screate_simple", ctx(path)));
        PlistHandle lcpl = intermediate_groups_lcpl(ctx(path));
        DatasetHandle ds(check_id(H5Dcreate2(file.get(), path.c_str(), file_type, space.get(),
                                             lcpl.get(), H5P_DEFAULT, H5P_DEFAULT),
                                  "H5Dcreate2", ctx(path)));
        if (count > 0) {
            check_status(H5Dwrite(ds.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data),
                         "H5Dwrite", ctx(path));
        }
        write_units_description(ds.get(), path, meta);
    }

    void write_buffer(const std::string& path, Table& t) {
        if (t.buffer.empty()) return;
        Hdf5Lock lock;
        const hsize_t n = t.buffer.size() / t.width;
        const hsize_t new_dims[2] = {t.rows_on_disk + n, t.width};
        check_status(H5Dset_extent(t.dataset.get(), new_dims), "H5Dset_extent", ctx(path));
        DataspaceHandle fspace(check_id(H5Dget_space(t.dataset.get()), "H5Dget_space", ctx(path)));
        const hsize_t start[2] = {t.rows_on_disk, 0};
        const hsize_t count[2] = {n, t.width};
        check_status(
            H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
            "H5Sselect_hyperslab", ctx(path));
        DataspaceHandle mspace(
            check_id(H5Screate_simple(t.rank, count, nullptr), "H5Screate_simple", ctx(path)));
        check_status(H5Dwrite(t.dataset.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(),
                              H5P_DEFAULT, t.buffer.data()),
                     "H5Dwrite", ctx(path));
        t.rows_on_disk += n;
        t.buffer.clear();
    }

    void write_all_buffers() {
        for (auto& [path, t] : tables) write_buffer(path, t);
    }

    hid_t object_for_attribute(const std::string& raw_path, ObjectHandle& holder) {
        require_open();
        const std::string path = normalize_object_path(raw_path, /*allow_root=*/true);
        if (path == "/") return file.get();
        if (!exists(path)) {
            throw Error(codes::not_found, "no object " + path + " in " + partial_path.string() +
                                              " to set an attribute on");
        }
        holder = ObjectHandle(
            check_id(H5Oopen(file.get(), path.c_str(), H5P_DEFAULT), "H5Oopen", ctx(path)));
        return holder.get();
    }
};

PayloadWriter::PayloadWriter(std::unique_ptr<State> state) : state_(std::move(state)) {}
PayloadWriter::PayloadWriter(PayloadWriter&&) noexcept = default;
PayloadWriter& PayloadWriter::operator=(PayloadWriter&&) noexcept = default;

PayloadWriter::~PayloadWriter() {
    if (!state_ || !state_->file.valid()) return;
    try {
        state_->write_all_buffers();
    } catch (...) {
        // Best effort only: rows after the last flush carry no guarantee anyway.
    }
    try {
        // Closing commits (fsynced); if that fails the file stays at its last commit.
        Hdf5Lock lock;
        state_->tables.clear();
        state_->file.close();
    } catch (...) {
        Hdf5Lock lock;
        state_->tables.clear();
        state_->file.reset();
    }
}

PayloadWriter PayloadWriter::create(const std::filesystem::path& final_path, const RootInfo& info) {
    require(!final_path.empty(), "payload path must not be empty");
    require(!info.spec_hash.empty(), "RootInfo.spec_hash must not be empty");
    require(!info.code_version.empty(), "RootInfo.code_version must not be empty");
    require(!info.series.empty(), "RootInfo.series must not be empty");
    require(nlohmann::json::accept(info.spec), "RootInfo.spec is not valid JSON text");

    auto state = std::make_unique<State>();
    state->final_path = final_path;
    state->partial_path = partial_path_for(final_path);
    FlushMarker marker(state->partial_path);
    // A journal left by an older partial of this path must never be applied to the new one.
    remove_or_throw(journal_path_for(state->partial_path));
    Hdf5Lock lock;
    PlistHandle fapl = payload_fapl(state->ctx());
    PlistHandle fcpl = payload_fcpl(state->ctx());
    state->file = FileHandle(
        check_id(H5Fcreate(state->partial_path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()),
                 "H5Fcreate", state->ctx()));
    const hid_t root = state->file.get();
    const Hdf5Context ctx = state->ctx("/");
    detail::write_attribute(root, "format_version", kFormatVersion, ctx);
    detail::write_attribute(root, "complete", std::int64_t{0}, ctx);
    detail::write_attribute(root, "spec", info.spec, ctx);
    detail::write_attribute(root, "spec_hash", info.spec_hash, ctx);
    detail::write_attribute(root, "seed", info.seed, ctx);
    detail::write_attribute(root, "code_version", info.code_version, ctx);
    detail::write_attribute(root, "series", info.series, ctx);
    detail::write_attribute(root, "created_at",
                            info.created_at.empty() ? utc_now_rfc3339() : info.created_at, ctx);
    check_status(H5Fflush(root, H5F_SCOPE_LOCAL), "H5Fflush", state->ctx());
    // The first commit: from here on, writes onto these bytes wait for the next one.
    commit_journal(root, state->ctx());
    marker.clear();
    return PayloadWriter(std::move(state));
}

PayloadWriter PayloadWriter::reopen(const std::filesystem::path& final_path,
                                    const std::map<std::string, std::int64_t>& row_counts) {
    auto state = std::make_unique<State>();
    state->final_path = final_path;
    state->partial_path = partial_path_for(final_path);
    const std::string name = state->partial_path.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(state->partial_path, ec)) {
        throw PartialUnusable("cannot resume: partial payload " + name + " does not exist");
    }
    if (std::filesystem::exists(FlushMarker::marker_path(state->partial_path), ec)) {
        throw PartialUnusable("cannot resume: the creation of " + name +
                              " was interrupted (marker " +
                              FlushMarker::marker_path(state->partial_path).string() +
                              " exists), the file may be torn");
    }
    try {
        // A kill inside a commit: the journal takes the file to one commit or the other.
        recover_journal(state->partial_path);
    } catch (const Error& e) {
        throw PartialUnusable("cannot resume from " + name + ": " + e.what());
    }
    Hdf5Lock lock;
    // Everything reopen changes (H5Fopen already rewrites the superblock) waits for the commit
    // at its end: a kill before it leaves the file as it was.
    try {
        PlistHandle fapl = payload_fapl(state->ctx(), /*clear_status_flags=*/true);
        state->file =
            FileHandle(check_id(H5Fopen(state->partial_path.c_str(), H5F_ACC_RDWR, fapl.get()),
                                "H5Fopen", state->ctx(), codes::format));
        const hid_t root = state->file.get();
        const nlohmann::json attrs = detail::read_all_attributes(root, state->ctx("/"));
        if (attrs.value("format_version", nlohmann::json()) != kFormatVersion) {
            throw Error(codes::format, name + " has format_version " +
                                           attrs.value("format_version", nlohmann::json()).dump() +
                                           ", this demlab writes " +
                                           std::to_string(kFormatVersion));
        }
        const nlohmann::json complete = attrs.value("complete", nlohmann::json());
        if (complete != 0 && complete != 1) {
            throw Error(codes::format, name + " has complete = " + complete.dump());
        }

        // Tables are the datasets with an unlimited first dimension. Check everything before
        // changing anything, so that a refused reopen leaves the partial file as it was.
        const auto datasets = list_datasets(root, state->ctx());
        for (const auto& [path, rows] : row_counts) {
            auto it = std::find_if(datasets.begin(), datasets.end(),
                                   [&](const auto& d) { return d.path == path && d.appendable; });
            if (it == datasets.end()) {
                throw Error(codes::format, "table " + path + " recorded in the checkpoint (" +
                                               std::to_string(rows) + " rows) is missing in " +
                                               name);
            }
            if (rows < 0 || static_cast<hsize_t>(rows) > it->dims[0]) {
                throw Error(codes::format, "table " + path + " in " + name + " holds " +
                                               std::to_string(it->dims[0]) +
                                               " rows, the checkpoint recorded " +
                                               std::to_string(rows));
            }
        }
        for (const auto& info : datasets) {
            if (!info.appendable) continue;
            auto wanted = row_counts.find(info.path);
            if (wanted == row_counts.end()) {
                // Created after the checkpoint: the resumed run creates it again.
                check_status(H5Ldelete(root, info.path.c_str(), H5P_DEFAULT), "H5Ldelete",
                             state->ctx(info.path));
                continue;
            }
            State::Table t;
            t.dataset = DatasetHandle(check_id(H5Dopen2(root, info.path.c_str(), H5P_DEFAULT),
                                               "H5Dopen2", state->ctx(info.path)));
            t.rank = static_cast<int>(info.dims.size());
            t.width = t.rank == 1 ? 1 : info.dims[1];
            t.chunk_rows = chunk_rows_of(t.dataset.get(), state->ctx(info.path));
            t.rows_on_disk = static_cast<hsize_t>(wanted->second);
            const hsize_t dims[2] = {t.rows_on_disk, t.width};
            check_status(H5Dset_extent(t.dataset.get(), dims), "H5Dset_extent",
                         state->ctx(info.path));
            // Read the kept rows once: a damaged chunk index shows up here, not later.
            verify_readable(t.dataset.get(), state->ctx(info.path));
            t.buffer.reserve(t.chunk_rows * t.width);
            state->tables.emplace(info.path, std::move(t));
        }
        // complete = 1 under the partial name: finalize() was killed between its commit and
        // the rename. Its rows up to the checkpoint are as good as any; the run finishes again.
        if (complete == 1)
            detail::write_attribute(root, "complete", std::int64_t{0}, state->ctx("/"));
        check_status(H5Fflush(root, H5F_SCOPE_LOCAL), "H5Fflush", state->ctx());
        commit_journal(root, state->ctx());
    } catch (const Error& e) {
        state->tables.clear();
        // Refused before any change (or HDF5 failed cleanly): a clean close keeps it consistent.
        state->file.close();
        throw PartialUnusable("cannot resume from " + name + ": " + e.what());
    }
    return PayloadWriter(std::move(state));
}

void PayloadWriter::write_array(const std::string& path, std::span<const double> data,
                                std::vector<hsize_t> dims, const Meta& meta) {
    state_->write_dataset(path, data.data(), data.size(), dims, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE,
                          meta);
}

void PayloadWriter::write_array(const std::string& path, std::span<const std::int32_t> data,
                                std::vector<hsize_t> dims, const Meta& meta) {
    state_->write_dataset(path, data.data(), data.size(), dims, H5T_STD_I32LE, H5T_NATIVE_INT32,
                          meta);
}

void PayloadWriter::write_array(const std::string& path, std::span<const std::int64_t> data,
                                std::vector<hsize_t> dims, const Meta& meta) {
    state_->write_dataset(path, data.data(), data.size(), dims, H5T_STD_I64LE, H5T_NATIVE_INT64,
                          meta);
}

void PayloadWriter::write_blob(const std::string& path, std::span<const std::byte> data,
                               const Meta& meta) {
    state_->write_dataset(path, data.data(), data.size(), {data.size()}, H5T_STD_U8LE,
                          H5T_NATIVE_UINT8, meta);
}

void PayloadWriter::create_table(const std::string& raw_path, hsize_t row_width, const Meta& meta) {
    state_->require_open();
    const std::string path = normalize_object_path(raw_path);
    require(
        row_width >= 1 && row_width <= 1'000'000,
        "table " + path + ": row_width " + std::to_string(row_width) + " is outside 1..1000000");
    require(!meta.description.empty(), "table " + path + ": description must not be empty");
    require(!meta.units.empty(), "table " + path + ": units must not be empty (\"1\" = none)");
    if (auto it = state_->tables.find(path); it != state_->tables.end()) {
        require(it->second.width == row_width, "table " + path + " exists with row_width " +
                                                   std::to_string(it->second.width) + ", not " +
                                                   std::to_string(row_width));
        return;
    }
    Hdf5Lock lock;
    const auto ctx = state_->ctx(path);
    require(!state_->exists(path), path + " already exists and is not an appendable table");
    State::Table t;
    t.width = row_width;
    t.rank = row_width == 1 ? 1 : 2;
    t.chunk_rows = std::max(kMinChunkRows, kChunkValues / row_width);
    const hsize_t dims[2] = {0, row_width};
    const hsize_t maxdims[2] = {H5S_UNLIMITED, row_width};
    const hsize_t chunk[2] = {t.chunk_rows, row_width};
    DataspaceHandle space(
        check_id(H5Screate_simple(t.rank, dims, maxdims), "H5Screate_simple", ctx));
    PlistHandle dcpl(check_id(H5Pcreate(H5P_DATASET_CREATE), "H5Pcreate", ctx));
    check_status(H5Pset_chunk(dcpl.get(), t.rank, chunk), "H5Pset_chunk", ctx);
    PlistHandle lcpl = intermediate_groups_lcpl(ctx);
    t.dataset = DatasetHandle(check_id(H5Dcreate2(state_->file.get(), path.c_str(), H5T_IEEE_F64LE,
                                                  space.get(), lcpl.get(), dcpl.get(), H5P_DEFAULT),
                                       "H5Dcreate2", ctx));
    state_->write_units_description(t.dataset.get(), path, meta);
    t.buffer.reserve(t.chunk_rows * row_width);
    state_->tables.emplace(path, std::move(t));
}

void PayloadWriter::append_row(const std::string& raw_path, std::span<const double> row) {
    state_->require_open();
    const std::string path = normalize_object_path(raw_path);
    State::Table& t = state_->table(path);
    require(row.size() == t.width, "table " + path + " has row_width " + std::to_string(t.width) +
                                       ", got a row of " + std::to_string(row.size()));
    t.buffer.insert(t.buffer.end(), row.begin(), row.end());
    if (t.buffer.size() >= t.chunk_rows * t.width) state_->write_buffer(path, t);
}

std::int64_t PayloadWriter::rows(const std::string& raw_path) const {
    state_->require_open();
    const State::Table& t = state_->table(normalize_object_path(raw_path));
    return static_cast<std::int64_t>(t.rows_on_disk + t.buffer.size() / t.width);
}

std::map<std::string, std::int64_t> PayloadWriter::row_counts() const {
    state_->require_open();
    std::map<std::string, std::int64_t> out;
    for (const auto& [path, t] : state_->tables) {
        out[path] = static_cast<std::int64_t>(t.rows_on_disk + t.buffer.size() / t.width);
    }
    return out;
}

void PayloadWriter::set_attribute(const std::string& path, const std::string& name,
                                  const std::string& value) {
    validate_attribute_name(name);
    Hdf5Lock lock;
    ObjectHandle holder;
    const hid_t obj = state_->object_for_attribute(path, holder);
    detail::write_attribute(obj, name, value, state_->ctx(path));
}

void PayloadWriter::set_attribute(const std::string& path, const std::string& name,
                                  const char* value) {
    set_attribute(path, name, std::string(value));
}

void PayloadWriter::set_attribute(const std::string& path, const std::string& name, double value) {
    validate_attribute_name(name);
    Hdf5Lock lock;
    ObjectHandle holder;
    const hid_t obj = state_->object_for_attribute(path, holder);
    detail::write_attribute(obj, name, value, state_->ctx(path));
}

void PayloadWriter::set_attribute(const std::string& path, const std::string& name,
                                  std::int64_t value) {
    validate_attribute_name(name);
    Hdf5Lock lock;
    ObjectHandle holder;
    const hid_t obj = state_->object_for_attribute(path, holder);
    detail::write_attribute(obj, name, value, state_->ctx(path));
}

void PayloadWriter::set_attribute(const std::string& path, const std::string& name,
                                  const std::vector<double>& value) {
    validate_attribute_name(name);
    Hdf5Lock lock;
    ObjectHandle holder;
    const hid_t obj = state_->object_for_attribute(path, holder);
    detail::write_attribute(obj, name, std::span<const double>(value), state_->ctx(path));
}

void PayloadWriter::flush() {
    state_->require_open();
    Hdf5Lock lock;
    state_->write_all_buffers();
    check_status(H5Fflush(state_->file.get(), H5F_SCOPE_LOCAL), "H5Fflush", state_->ctx());
    // All or nothing: until the journal is complete the file on disk is the previous commit.
    commit_journal(state_->file.get(), state_->ctx());
}

void PayloadWriter::finalize(double wall_time_s, std::int64_t steps,
                             const nlohmann::json& extra_root_attributes) {
    state_->require_open();
    require(wall_time_s >= 0.0, "finalize: wall_time_s must be >= 0");
    require(steps >= 0, "finalize: steps must be >= 0");
    require(extra_root_attributes.is_object(), "finalize: extra root attributes must be an object");
    for (const auto& [key, value] : extra_root_attributes.items()) {
        validate_attribute_name(key);
        require(std::find(std::begin(kReservedRootAttributes), std::end(kReservedRootAttributes),
                          key) == std::end(kReservedRootAttributes),
                "finalize: root attribute '" + key + "' is reserved");
    }
    {
        Hdf5Lock lock;
        const hid_t root = state_->file.get();
        const auto ctx = state_->ctx("/");
        state_->write_all_buffers();
        for (const auto& [key, value] : extra_root_attributes.items()) {
            if (value.is_string()) {
                detail::write_attribute(root, key, value.get<std::string>(), ctx);
            } else if (value.is_number_integer()) {
                detail::write_attribute(root, key, value.get<std::int64_t>(), ctx);
            } else if (value.is_number()) {
                detail::write_attribute(root, key, value.get<double>(), ctx);
            } else if (value.is_array() && !value.empty() &&
                       std::all_of(value.begin(), value.end(),
                                   [](const auto& v) { return v.is_number(); })) {
                const auto numbers = value.get<std::vector<double>>();
                detail::write_attribute(root, key, std::span<const double>(numbers), ctx);
            } else {
                detail::write_attribute(root, key, value.dump(), ctx);
            }
        }
        detail::write_attribute(root, "wall_time_s", wall_time_s, ctx);
        detail::write_attribute(root, "steps", steps, ctx);
        detail::write_attribute(root, "complete", std::int64_t{1}, ctx);
        state_->tables.clear();
        // The close commits (journalled, fsynced): a kill before the rename leaves a partial
        // that reopen() still takes.
        if (!state_->file.close()) throw_hdf5_error(codes::io, "H5Fclose", state_->ctx());
    }
    rename_durably(state_->partial_path, state_->final_path);
}

const std::filesystem::path& PayloadWriter::final_path() const { return state_->final_path; }
std::filesystem::path PayloadWriter::partial_path() const { return state_->partial_path; }
bool PayloadWriter::is_open() const { return state_ && state_->file.valid(); }

}  // namespace demlab::store
