#include "store/hdf5_file.hpp"

#include <algorithm>

#include "store/hdf5_attributes.hpp"
#include "store/journal_driver.hpp"

namespace demlab::store::detail {

PlistHandle payload_fapl(const Hdf5Context& ctx, bool clear_status_flags) {
    PlistHandle fapl(check_id(H5Pcreate(H5P_FILE_ACCESS), "H5Pcreate", ctx));
    // The 1.10 format, pinned: checksummed metadata (a damaged file fails loudly instead of
    // reading wrong) and extensible-array chunk indexes, which never move the entries of rows
    // already written (a v1 B-tree split does).
    check_status(H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_V110, H5F_LIBVER_V110),
                 "H5Pset_libver_bounds", ctx);
    // A strong close degree closes every object of the file with it: no half-closed files.
    check_status(H5Pset_fclose_degree(fapl.get(), H5F_CLOSE_STRONG), "H5Pset_fclose_degree", ctx);
    // Flushes and closes all-or-nothing (a kill inside one no longer tears the file).
    set_journal_driver(fapl.get(), ctx);
    // Keep dirty metadata in memory until H5Fflush: between two flushes the file's metadata on
    // disk stays exactly what the last flush wrote, so a SIGKILL cannot leave it half-updated.
    H5AC_cache_config_t config;
    config.version = H5AC__CURR_CACHE_CONFIG_VERSION;
    check_status(H5Pget_mdc_config(fapl.get(), &config), "H5Pget_mdc_config", ctx);
    config.incr_mode = H5C_incr__off;
    config.flash_incr_mode = H5C_flash_incr__off;
    config.decr_mode = H5C_decr__off;
    config.evictions_enabled = false;
    check_status(H5Pset_mdc_config(fapl.get(), &config), "H5Pset_mdc_config", ctx);
    if (clear_status_flags) {
        // A 1.10-format file records "open for writing" in its superblock; after a SIGKILL the
        // flag stays set and H5Fopen refuses the file. This is the library's own property for
        // clearing it (what h5clear -s uses); where a build lacks it, reopen fails loudly.
        static const char* kClear = "clear_status_flags";
        if (check_tri(H5Pexist(fapl.get(), kClear), "H5Pexist(clear_status_flags)", ctx)) {
            hbool_t clear = 1;
            check_status(H5Pset(fapl.get(), kClear, &clear), "H5Pset(clear_status_flags)", ctx);
        }
    }
    return fapl;
}

PlistHandle payload_fcpl(const Hdf5Context& ctx) {
    PlistHandle fcpl(check_id(H5Pcreate(H5P_FILE_CREATE), "H5Pcreate", ctx));
    check_status(H5Pset_file_space_strategy(fcpl.get(), H5F_FSPACE_STRATEGY_NONE, 0, 1),
                 "H5Pset_file_space_strategy", ctx);
    return fcpl;
}

PlistHandle intermediate_groups_lcpl(const Hdf5Context& ctx) {
    PlistHandle lcpl(check_id(H5Pcreate(H5P_LINK_CREATE), "H5Pcreate", ctx));
    check_status(H5Pset_create_intermediate_group(lcpl.get(), 1),
                 "H5Pset_create_intermediate_group", ctx);
    return lcpl;
}

bool link_exists(hid_t file, const std::string& path, const Hdf5Context& ctx) {
    if (path == "/") return true;
    // H5Lexists fails (rather than answering false) when a parent is missing: walk down.
    for (std::size_t pos = path.find('/', 1);; pos = path.find('/', pos + 1)) {
        const std::string prefix = path.substr(0, pos);
        if (!check_tri(H5Lexists(file, prefix.c_str(), H5P_DEFAULT), "H5Lexists", ctx)) {
            return false;
        }
        if (pos == std::string::npos) return true;
    }
}

H5I_type_t object_type(hid_t file, const std::string& path, const Hdf5Context& ctx) {
    ObjectHandle obj(check_id(H5Oopen(file, path.c_str(), H5P_DEFAULT), "H5Oopen", ctx));
    return H5Iget_type(obj.get());
}

namespace {

struct Walk {
    std::vector<std::string> hard_links;
};

herr_t collect_hard_link(hid_t, const char* name, const H5L_info_t* info, void* data) {
    if (info->type == H5L_TYPE_HARD) static_cast<Walk*>(data)->hard_links.emplace_back(name);
    return 0;
}

void walk(hid_t file, const std::string& group, const Hdf5Context& ctx,
          std::vector<RawDatasetInfo>& out, int depth) {
    if (depth > 32) return;  // deeper than any payload; also stops hard-link cycles
    GroupHandle g(check_id(H5Gopen2(file, group.c_str(), H5P_DEFAULT), "H5Gopen2",
                           {ctx.file, group}, codes::format));
    Walk links;
    hsize_t idx = 0;
    check_status(H5Literate(g.get(), H5_INDEX_NAME, H5_ITER_INC, &idx, collect_hard_link, &links),
                 "H5Literate", {ctx.file, group}, codes::format);
    for (const auto& name : links.hard_links) {
        const std::string path = (group == "/" ? "" : group) + "/" + name;
        const Hdf5Context here{ctx.file, path};
        ObjectHandle obj(
            check_id(H5Oopen(file, path.c_str(), H5P_DEFAULT), "H5Oopen", here, codes::format));
        const H5I_type_t type = H5Iget_type(obj.get());
        if (type == H5I_GROUP) {
            walk(file, path, ctx, out, depth + 1);
        } else if (type == H5I_DATASET) {
            RawDatasetInfo info;
            info.path = path;
            DataspaceHandle space(check_id(H5Dget_space(obj.get()), "H5Dget_space", here));
            const int rank = H5Sget_simple_extent_ndims(space.get());
            if (rank < 0) throw_hdf5_error(codes::format, "H5Sget_simple_extent_ndims", here);
            info.dims.resize(static_cast<std::size_t>(rank));
            std::vector<hsize_t> maxdims(static_cast<std::size_t>(rank));
            check_status(H5Sget_simple_extent_dims(space.get(), info.dims.data(), maxdims.data()),
                         "H5Sget_simple_extent_dims", here, codes::format);
            info.appendable = rank >= 1 && maxdims[0] == H5S_UNLIMITED;
            TypeHandle dtype(check_id(H5Dget_type(obj.get()), "H5Dget_type", here));
            info.dtype = dtype_name(dtype.get());
            out.push_back(std::move(info));
        }
    }
}

}  // namespace

std::vector<RawDatasetInfo> list_datasets(hid_t file, const Hdf5Context& ctx) {
    std::vector<RawDatasetInfo> out;
    walk(file, "/", ctx, out, 0);
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) { return a.path < b.path; });
    return out;
}

hsize_t chunk_rows_of(hid_t dataset, const Hdf5Context& ctx) {
    PlistHandle dcpl(check_id(H5Dget_create_plist(dataset), "H5Dget_create_plist", ctx));
    hsize_t chunk[8] = {};
    const int rank = H5Pget_chunk(dcpl.get(), 8, chunk);
    if (rank < 1) throw_hdf5_error(codes::format, "H5Pget_chunk (table is not chunked)", ctx);
    return std::max<hsize_t>(1, chunk[0]);
}

void verify_readable(hid_t dataset, const Hdf5Context& ctx) {
    DataspaceHandle fspace(check_id(H5Dget_space(dataset), "H5Dget_space", ctx));
    const int rank = H5Sget_simple_extent_ndims(fspace.get());
    if (rank < 1 || rank > 2) throw_hdf5_error(codes::format, "table rank check", ctx);
    hsize_t dims[2] = {0, 1};
    check_status(H5Sget_simple_extent_dims(fspace.get(), dims, nullptr),
                 "H5Sget_simple_extent_dims", ctx);
    const hsize_t block = std::max<hsize_t>(1, 65536 / dims[1]);
    std::vector<double> buf;
    for (hsize_t row = 0; row < dims[0]; row += block) {
        const hsize_t start[2] = {row, 0};
        const hsize_t count[2] = {std::min(block, dims[0] - row), dims[1]};
        check_status(
            H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start, nullptr, count, nullptr),
            "H5Sselect_hyperslab", ctx);
        DataspaceHandle mspace(
            check_id(H5Screate_simple(rank, count, nullptr), "H5Screate_simple", ctx));
        buf.resize(count[0] * count[1]);
        check_status(H5Dread(dataset, H5T_NATIVE_DOUBLE, mspace.get(), fspace.get(), H5P_DEFAULT,
                             buf.data()),
                     "H5Dread (verifying kept rows)", ctx, codes::format);
    }
}

}  // namespace demlab::store::detail
