#pragma once
// Internal to demlab_spec: the reference JSON Schema validator (valijson 1.0, draft-07, strong
// types). Kept in its own translation unit: its headers are slow to compile and trip a GCC 12
// -Wrestrict false positive (see CMakeLists.txt).

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace demlab::spec::detail {

/// Validates `document` against the embedded schema `name`; nullopt when valid, else the first
/// error as (JSON pointer, valijson's description). Thread-safe.
std::optional<std::pair<std::string, std::string>> valijson_first_error(
    std::string_view name, const nlohmann::json& document);

}  // namespace demlab::spec::detail
