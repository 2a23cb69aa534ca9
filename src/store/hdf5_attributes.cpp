#include "store/hdf5_attributes.hpp"

#include <vector>

namespace demlab::store::detail {
namespace {

// Deletes an existing attribute so that writing one replaces it (type or shape may change).
void remove_if_present(hid_t obj, const std::string& name, const Hdf5Context& ctx) {
    if (check_tri(H5Aexists(obj, name.c_str()), "H5Aexists(" + name + ")", ctx)) {
        check_status(H5Adelete(obj, name.c_str()), "H5Adelete(" + name + ")", ctx);
    }
}

void write_raw(hid_t obj, const std::string& name, hid_t file_type, hid_t mem_type, hid_t space,
               const void* data, const Hdf5Context& ctx) {
    remove_if_present(obj, name, ctx);
    AttributeHandle attr(
        check_id(H5Acreate2(obj, name.c_str(), file_type, space, H5P_DEFAULT, H5P_DEFAULT),
                 "H5Acreate2(" + name + ")", ctx));
    check_status(H5Awrite(attr.get(), mem_type, data), "H5Awrite(" + name + ")", ctx);
}

TypeHandle utf8_vlen_string(const Hdf5Context& ctx) {
    TypeHandle type(check_id(H5Tcopy(H5T_C_S1), "H5Tcopy", ctx));
    check_status(H5Tset_size(type.get(), H5T_VARIABLE), "H5Tset_size", ctx);
    check_status(H5Tset_cset(type.get(), H5T_CSET_UTF8), "H5Tset_cset", ctx);
    return type;
}

DataspaceHandle scalar_space(const Hdf5Context& ctx) {
    return DataspaceHandle(check_id(H5Screate(H5S_SCALAR), "H5Screate", ctx));
}

std::string read_string(hid_t attr, hid_t file_type, const std::string& name,
                        const Hdf5Context& ctx) {
    DataspaceHandle space(check_id(H5Aget_space(attr), "H5Aget_space(" + name + ")", ctx));
    if (H5Sget_simple_extent_npoints(space.get()) != 1) {
        throw Error(codes::format, "attribute '" + name + "' of " + ctx.file + ":" + ctx.object +
                                       " is a string array, expected one string");
    }
    const htri_t variable = H5Tis_variable_str(file_type);
    check_tri(variable, "H5Tis_variable_str", ctx);
    if (variable > 0) {
        TypeHandle mem = utf8_vlen_string(ctx);
        char* value = nullptr;
        check_status(H5Aread(attr, mem.get(), &value), "H5Aread(" + name + ")", ctx);
        std::string out = value ? value : "";
        H5Dvlen_reclaim(mem.get(), space.get(), H5P_DEFAULT, &value);
        return out;
    }
    const std::size_t size = H5Tget_size(file_type);
    std::string out(size, '\0');
    TypeHandle mem(check_id(H5Tcopy(file_type), "H5Tcopy", ctx));
    check_status(H5Aread(attr, mem.get(), out.data()), "H5Aread(" + name + ")", ctx);
    out.resize(out.find('\0') == std::string::npos ? out.size() : out.find('\0'));
    return out;
}

}  // namespace

void write_attribute(hid_t obj, const std::string& name, const std::string& value,
                     const Hdf5Context& ctx) {
    TypeHandle type = utf8_vlen_string(ctx);
    DataspaceHandle space = scalar_space(ctx);
    const char* ptr = value.c_str();
    write_raw(obj, name, type.get(), type.get(), space.get(), &ptr, ctx);
}

void write_attribute(hid_t obj, const std::string& name, double value, const Hdf5Context& ctx) {
    DataspaceHandle space = scalar_space(ctx);
    write_raw(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), &value, ctx);
}

void write_attribute(hid_t obj, const std::string& name, std::int64_t value,
                     const Hdf5Context& ctx) {
    DataspaceHandle space = scalar_space(ctx);
    write_raw(obj, name, H5T_STD_I64LE, H5T_NATIVE_INT64, space.get(), &value, ctx);
}

void write_attribute(hid_t obj, const std::string& name, std::span<const double> value,
                     const Hdf5Context& ctx) {
    const hsize_t n = value.size();
    DataspaceHandle space(check_id(H5Screate_simple(1, &n, nullptr), "H5Screate_simple", ctx));
    write_raw(obj, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, space.get(), value.data(), ctx);
}

nlohmann::json read_attribute_json(hid_t obj, const std::string& name, const Hdf5Context& ctx) {
    AttributeHandle attr(check_id(H5Aopen(obj, name.c_str(), H5P_DEFAULT), "H5Aopen(" + name + ")",
                                  ctx, codes::format));
    TypeHandle type(check_id(H5Aget_type(attr.get()), "H5Aget_type(" + name + ")", ctx));
    const H5T_class_t cls = H5Tget_class(type.get());
    if (cls == H5T_STRING) return read_string(attr.get(), type.get(), name, ctx);
    if (cls != H5T_INTEGER && cls != H5T_FLOAT) return nullptr;

    DataspaceHandle space(check_id(H5Aget_space(attr.get()), "H5Aget_space(" + name + ")", ctx));
    const int rank = H5Sget_simple_extent_ndims(space.get());
    const hssize_t n = H5Sget_simple_extent_npoints(space.get());
    if (rank < 0 || n < 0) throw_hdf5_error(codes::format, "reading the shape of " + name, ctx);
    nlohmann::json out = nlohmann::json::array();
    if (cls == H5T_INTEGER) {
        std::vector<std::int64_t> values(static_cast<std::size_t>(n));
        check_status(H5Aread(attr.get(), H5T_NATIVE_INT64, values.data()), "H5Aread(" + name + ")",
                     ctx);
        for (auto v : values) out.push_back(v);
    } else {
        std::vector<double> values(static_cast<std::size_t>(n));
        check_status(H5Aread(attr.get(), H5T_NATIVE_DOUBLE, values.data()), "H5Aread(" + name + ")",
                     ctx);
        for (auto v : values) out.push_back(v);
    }
    if (rank == 0 && out.size() == 1) return out[0];
    return out;
}

nlohmann::json read_all_attributes(hid_t obj, const Hdf5Context& ctx) {
    std::vector<std::string> names;
    auto collect = [](hid_t, const char* name, const H5A_info_t*, void* data) -> herr_t {
        static_cast<std::vector<std::string>*>(data)->emplace_back(name);
        return 0;
    };
    hsize_t idx = 0;
    check_status(H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, collect, &names), "H5Aiterate2",
                 ctx);
    nlohmann::json out = nlohmann::json::object();
    for (const auto& name : names) out[name] = read_attribute_json(obj, name, ctx);
    return out;
}

std::optional<std::string> read_string_attribute(hid_t obj, const std::string& name,
                                                 const Hdf5Context& ctx) {
    if (!check_tri(H5Aexists(obj, name.c_str()), "H5Aexists(" + name + ")", ctx)) {
        return std::nullopt;
    }
    nlohmann::json value = read_attribute_json(obj, name, ctx);
    if (!value.is_string()) {
        throw Error(codes::format, "attribute '" + name + "' of " + ctx.file + ":" + ctx.object +
                                       " is not a string");
    }
    return value.get<std::string>();
}

std::string dtype_name(hid_t type) {
    const std::size_t size = H5Tget_size(type);
    switch (H5Tget_class(type)) {
        case H5T_FLOAT:
            return "float" + std::to_string(8 * size);
        case H5T_INTEGER:
            return (H5Tget_sign(type) == H5T_SGN_NONE ? "uint" : "int") + std::to_string(8 * size);
        case H5T_STRING:
            return "string";
        default:
            return "other";
    }
}

}  // namespace demlab::store::detail
