#pragma once
// Attribute and type helpers shared by PayloadWriter and PayloadReader (internal to the module).
// Callers must hold Hdf5Lock.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <string>

#include "store/hdf5_handle.hpp"

namespace demlab::store::detail {

/// Writes (replacing any existing attribute of that name) a UTF-8 variable-length string.
void write_attribute(hid_t obj, const std::string& name, const std::string& value,
                     const Hdf5Context& ctx);
void write_attribute(hid_t obj, const std::string& name, double value, const Hdf5Context& ctx);
void write_attribute(hid_t obj, const std::string& name, std::int64_t value,
                     const Hdf5Context& ctx);
/// 1-D float64 attribute of value.size() elements.
void write_attribute(hid_t obj, const std::string& name, std::span<const double> value,
                     const Hdf5Context& ctx);

/// Value of one attribute as JSON: string, integer, number, or array (flattened) of those;
/// null for types this module does not write (compound, enum, ...).
nlohmann::json read_attribute_json(hid_t obj, const std::string& name, const Hdf5Context& ctx);

/// Every attribute of an object, in name order.
nlohmann::json read_all_attributes(hid_t obj, const Hdf5Context& ctx);

/// The string attribute `name`, or nullopt when absent. Throws codes::format if it is not a string.
std::optional<std::string> read_string_attribute(hid_t obj, const std::string& name,
                                                 const Hdf5Context& ctx);

/// "float64", "int32", "uint8", "string", ... for an HDF5 datatype.
std::string dtype_name(hid_t type);

}  // namespace demlab::store::detail
