#pragma once
// Validation of experiment requests against proto/schemas/experiment.schema.json plus the rules
// between fields that a schema cannot say.

#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <vector>

#include "spec/problem.hpp"

namespace demlab::spec {

/// Every problem of one experiment request (empty = valid). Schema validity is decided by
/// valijson; each violation is reported with a stable code (proto/problems.md), the JSON pointer
/// of the field, the offending value, the allowed range taken from the schema, and a detail such
/// as "/assembly/generate/particles: 500000 is above the maximum 200000 (allowed 16..200000)".
/// Then the rules between fields: series-only fields (n, phi only with Series III/IV; gamma_o,
/// condition, increment only with Series IV; gamma_max not with Series IV), fields required by a
/// series (n for III/IV; gamma_o and condition for IV), increment.sign only with conditions 1/3
/// and increment.gradient_ratio only with 4/5, d_min < d_max, and every snapshot within the
/// loading (<= gamma_max, or <= gamma_o + increment.size for Series IV). Thread-safe.
std::vector<Problem> validate_experiment(const nlohmann::json& request);

/// Parses request text as JSON. On failure returns nullopt and appends demlab.request.001
/// (pointer "", detail with the byte offset and the parser's reason) to `problems`.
std::optional<nlohmann::json> parse_request(std::string_view text, std::vector<Problem>& problems);

}  // namespace demlab::spec
