#include "store/payload_reader.hpp"

#include <algorithm>

#include "store/error.hpp"
#include "store/hdf5_attributes.hpp"
#include "store/hdf5_file.hpp"
#include "store/hdf5_handle.hpp"
#include "store/object_path.hpp"
#include "store/payload_writer.hpp"

namespace demlab::store {
using namespace detail;  // module-internal helpers

struct PayloadReader::State {
    std::filesystem::path path;
    FileHandle file;
    std::vector<DatasetInfo> datasets;

    Hdf5Context ctx(const std::string& object = "") const { return {path.string(), object}; }

    // The dataset at a normalised path, or nullptr.
    const DatasetInfo* lookup(const std::string& p) const {
        auto it =
            std::lower_bound(datasets.begin(), datasets.end(), p,
                             [](const DatasetInfo& d, const std::string& k) { return d.path < k; });
        return it != datasets.end() && it->path == p ? &*it : nullptr;
    }

    const DatasetInfo& find(const std::string& raw_path) const {
        const std::string p = normalize_object_path(raw_path);
        const DatasetInfo* info = lookup(p);
        if (info == nullptr)
            throw Error(codes::not_found, "no dataset " + p + " in " + path.string());
        return *info;
    }

    // Reads the selected part of `info` (whole dataset when `start` is empty) as float64.
    Array read(const DatasetInfo& info, const std::vector<hsize_t>& start,
               const std::vector<hsize_t>& count) const {
        if (info.dtype.rfind("float", 0) != 0 && info.dtype.rfind("int", 0) != 0 &&
            info.dtype.rfind("uint", 0) != 0) {
            throw Error(codes::format, "dataset " + info.path + " in " + path.string() + " is " +
                                           info.dtype + ", not numeric");
        }
        Array out;
        out.dims = start.empty() ? info.dims : count;
        hsize_t n = 1;
        for (auto d : out.dims) n *= d;
        out.data.resize(n);
        if (n == 0) return out;
        Hdf5Lock lock;
        const auto here = ctx(info.path);
        DatasetHandle ds(
            check_id(H5Dopen2(file.get(), info.path.c_str(), H5P_DEFAULT), "H5Dopen2", here));
        if (start.empty()) {
            check_status(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                                 out.data.data()),
                         "H5Dread", here);
            return out;
        }
        DataspaceHandle fspace(check_id(H5Dget_space(ds.get()), "H5Dget_space", here));
        check_status(H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr,
                                         count.data(), nullptr),
                     "H5Sselect_hyperslab", here);
        DataspaceHandle mspace(
            check_id(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr),
                     "H5Screate_simple", here));
        check_status(H5Dread(ds.get(), H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT,
                             out.data.data()),
                     "H5Dread", here);
        return out;
    }
};

PayloadReader::PayloadReader(std::unique_ptr<State> state) : state_(std::move(state)) {}
PayloadReader::PayloadReader(PayloadReader&&) noexcept = default;
PayloadReader& PayloadReader::operator=(PayloadReader&&) noexcept = default;
PayloadReader::~PayloadReader() = default;

PayloadReader PayloadReader::open(const std::filesystem::path& path) {
    auto state = std::make_unique<State>();
    state->path = path;
    const std::string name = path.string();
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) {
        throw Error(codes::io, "payload " + name + " does not exist or is not a regular file");
    }
    Hdf5Lock lock;
    PlistHandle fapl = payload_fapl(state->ctx());
    state->file = FileHandle(check_id(H5Fopen(path.c_str(), H5F_ACC_RDONLY, fapl.get()),
                                      "opening as HDF5 (H5Fopen)", state->ctx(), codes::format));
    const hid_t root = state->file.get();
    const auto root_ctx = state->ctx("/");
    if (!check_tri(H5Aexists(root, "format_version"), "H5Aexists", root_ctx)) {
        throw Error(codes::format_version, "payload " + name +
                                               " has no format_version attribute (not a demlab "
                                               "payload; this demlab supports format_version " +
                                               std::to_string(kFormatVersion) + ")");
    }
    const nlohmann::json version = read_attribute_json(root, "format_version", root_ctx);
    if (version != kFormatVersion) {
        throw Error(codes::format_version, "payload format_version " + version.dump() +
                                               " is not supported by this demlab (supports " +
                                               std::to_string(kFormatVersion) + "): " + name);
    }
    for (auto& raw : list_datasets(root, state->ctx())) {
        DatasetInfo info;
        info.path = std::move(raw.path);
        info.dims = std::move(raw.dims);
        info.dtype = std::move(raw.dtype);
        info.appendable = raw.appendable;
        const auto here = state->ctx(info.path);
        DatasetHandle ds(
            check_id(H5Dopen2(root, info.path.c_str(), H5P_DEFAULT), "H5Dopen2", here));
        info.units = read_string_attribute(ds.get(), "units", here).value_or("");
        info.description = read_string_attribute(ds.get(), "description", here).value_or("");
        state->datasets.push_back(std::move(info));
    }
    return PayloadReader(std::move(state));
}

bool PayloadReader::complete() const {
    Hdf5Lock lock;
    const auto ctx = state_->ctx("/");
    if (!check_tri(H5Aexists(state_->file.get(), "complete"), "H5Aexists", ctx)) return false;
    return read_attribute_json(state_->file.get(), "complete", ctx) == 1;
}

nlohmann::json PayloadReader::root_attributes() const {
    Hdf5Lock lock;
    return read_all_attributes(state_->file.get(), state_->ctx("/"));
}

nlohmann::json PayloadReader::attributes(const std::string& raw_path) const {
    const std::string p = normalize_object_path(raw_path, /*allow_root=*/true);
    Hdf5Lock lock;
    if (p == "/") return read_all_attributes(state_->file.get(), state_->ctx(p));
    if (!link_exists(state_->file.get(), p, state_->ctx(p))) {
        throw Error(codes::not_found, "no object " + p + " in " + state_->path.string());
    }
    ObjectHandle obj(
        check_id(H5Oopen(state_->file.get(), p.c_str(), H5P_DEFAULT), "H5Oopen", state_->ctx(p)));
    return read_all_attributes(obj.get(), state_->ctx(p));
}

std::string PayloadReader::string_attribute(const std::string& path,
                                            const std::string& name) const {
    const nlohmann::json all = attributes(path);
    auto it = all.find(name);
    if (it == all.end()) {
        throw Error(codes::not_found,
                    "no attribute '" + name + "' on " + path + " in " + state_->path.string());
    }
    if (!it->is_string()) {
        throw Error(codes::format, "attribute '" + name + "' on " + path + " in " +
                                       state_->path.string() + " is not a string");
    }
    return it->get<std::string>();
}

const std::vector<DatasetInfo>& PayloadReader::list() const { return state_->datasets; }

bool PayloadReader::has_dataset(const std::string& path) const {
    return is_valid_object_path(path) && state_->lookup(normalize_object_path(path)) != nullptr;
}

const DatasetInfo& PayloadReader::info(const std::string& path) const { return state_->find(path); }

Array PayloadReader::read(const std::string& path) const {
    return state_->read(state_->find(path), {}, {});
}

Array PayloadReader::read_slice(const std::string& path, std::int64_t row_begin,
                                std::int64_t row_end, std::int64_t col_begin,
                                std::int64_t col_end) const {
    const DatasetInfo& info = state_->find(path);
    auto shape = [&] {
        std::string s = "[";
        for (std::size_t i = 0; i < info.dims.size(); ++i) {
            s += (i ? ", " : "") + std::to_string(info.dims[i]);
        }
        return s + "]";
    };
    auto fail = [&](const std::string& why) {
        throw Error(codes::bad_slice, "slice of " + info.path + " (shape " + shape() + ") in " +
                                          state_->path.string() + ": " + why);
    };
    if (info.dims.empty()) fail("the dataset is a scalar and has no rows");
    // One range against one extent; returns [begin, clamped end).
    auto range = [&](const char* what, std::int64_t begin, std::int64_t end, hsize_t extent) {
        const auto ext = static_cast<std::int64_t>(extent);
        const std::string b = std::to_string(begin), e = std::to_string(end);
        if (begin < 0) fail(std::string(what) + "_begin " + b + " is negative");
        if (end < begin) {
            fail(std::string(what) + "_end " + e + " is before " + what + "_begin " + b);
        }
        if (begin > ext) {
            fail(std::string(what) + "_begin " + b + " is beyond the extent " +
                 std::to_string(ext) + " (allowed 0.." + std::to_string(ext) + ")");
        }
        return std::pair<hsize_t, hsize_t>(static_cast<hsize_t>(begin),
                                           static_cast<hsize_t>(std::min(end, ext)));
    };
    const auto rows = range("row", row_begin, row_end, info.dims[0]);
    std::vector<hsize_t> start{rows.first};
    std::vector<hsize_t> count{rows.second - rows.first};
    if (info.dims.size() == 1) {
        if (col_begin != 0 || col_end < 1) {
            fail("the dataset is 1-D (a single column): col_begin must be 0 and col_end >= 1");
        }
    } else {
        const auto cols = range("col", col_begin, col_end, info.dims[1]);
        start.push_back(cols.first);
        count.push_back(cols.second - cols.first);
        for (std::size_t i = 2; i < info.dims.size(); ++i) {
            start.push_back(0);
            count.push_back(info.dims[i]);
        }
    }
    return state_->read(info, start, count);
}

std::vector<std::byte> PayloadReader::read_blob(const std::string& path) const {
    const DatasetInfo& info = state_->find(path);
    if (info.dtype != "uint8" || info.dims.size() != 1) {
        throw Error(codes::format, "dataset " + info.path + " in " + state_->path.string() +
                                       " is not a blob (1-D uint8)");
    }
    std::vector<std::byte> out(info.dims[0]);
    if (out.empty()) return out;
    Hdf5Lock lock;
    const auto here = state_->ctx(info.path);
    DatasetHandle ds(
        check_id(H5Dopen2(state_->file.get(), info.path.c_str(), H5P_DEFAULT), "H5Dopen2", here));
    check_status(H5Dread(ds.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, out.data()),
                 "H5Dread", here);
    return out;
}

const std::filesystem::path& PayloadReader::path() const { return state_->path; }

}  // namespace demlab::store
