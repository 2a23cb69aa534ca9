#pragma once
// The JSON Schemas of proto/schemas/, embedded into the library at build time.

#include <nlohmann/json.hpp>
#include <string_view>

namespace demlab::spec {

/// Text of an embedded schema by short name: "experiment", "campaign", "job" or "problem"
/// (proto/schemas/<name>.schema.json). Throws std::out_of_range for any other name.
std::string_view schema_text(std::string_view name);

/// The same schema parsed once (thread-safe, lives for the whole program).
const nlohmann::json& schema_json(std::string_view name);

}  // namespace demlab::spec
