#pragma once
// Internal to demlab_spec: a walker over our own schemas that explains violations with stable
// codes, pointers and allowed ranges, enforces the x- extension keywords and fills defaults.
//
// It understands the subset of draft-07 that proto/schemas uses: type (one name), const, enum,
// minimum/maximum, exclusiveMinimum/exclusiveMaximum (numbers), minLength/maxLength/pattern,
// items (one schema)/minItems/maxItems/uniqueItems, properties/required/additionalProperties
// (false or a schema)/minProperties/propertyNames, and oneOf whose branches are objects that
// each require one distinct key ("exactly one of"). valijson stays the reference validator; the
// walker only explains (validate.cpp cross-checks the two).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "spec/problem.hpp"

namespace demlab::spec::detail {

/// What the x- keywords depend on, read from the document root (only when valid).
struct WalkContext {
    std::optional<std::string> series;      ///< "I".."IV" when /series is a valid series
    std::optional<std::int64_t> condition;  ///< 1..5 when Series IV and /loading/condition valid
    const nlohmann::json* root = nullptr;   ///< the document (for x-unless)
};

/// Reads series and condition from an experiment document (any JSON value).
WalkContext experiment_context(const nlohmann::json& root);

/// Appends every violation of `schema` by `value` (at `pointer`) to `out`.
void check(const nlohmann::json& schema, const nlohmann::json& value, const std::string& pointer,
           const WalkContext& ctx, std::vector<Problem>& out);

/// Fills defaults at every level (into the chosen oneOf branch too), skipping fields the
/// x- keywords exclude; converts "number" fields to double (-0.0 to 0.0) and "integer" fields
/// to int64. Precondition: `value` is valid against `schema`.
void fill_defaults(const nlohmann::json& schema, nlohmann::json& value, const WalkContext& ctx);

/// Removes the fields whose value is their "x-identity-omits" value: fields added after jobs were
/// already stored, which name there the value every earlier job ran with, so that a job's
/// identity (spec_hash) stays what it was when it ran without them. That value is not always
/// the default: a default changed later (assembly.generate.relaxation, now "fire") gives the
/// specs that leave the field out a new identity, while the ones that name the old value keep
/// theirs. The canonical spec itself keeps every field (it says what ran).
void drop_late_defaults(const nlohmann::json& schema, nlohmann::json& value);

/// RFC 6901 escaping of one reference token ("~" -> "~0", "/" -> "~1").
std::string escape_token(std::string_view token);

/// Shortest round-trip text of a double ("0.35", "1e-05", "200000").
std::string format_number(double x);

/// Allowed numeric range of a schema as text: "16..200000", "> 0 and <= 0.35"; "" if unbounded.
std::string range_text(const nlohmann::json& schema);

/// What a schema accepts, in words: "an integer 16..200000", "one of \"I\", \"II\"", ...
std::string expectation_text(const nlohmann::json& schema);

/// s itself, or its first max_bytes (cut at a code point boundary) followed by "...".
std::string utf8_prefix(const std::string& s, std::size_t max_bytes);

/// A value for messages: compact JSON, long strings cut to 60 characters.
std::string value_text(const nlohmann::json& value);

/// The value itself, or for a string longer than 200 characters its first 200 and "...".
nlohmann::json value_for_problem(const nlohmann::json& value);

/// Validates `document` against the embedded schema `name` ("experiment" or "campaign"): valijson
/// decides validity, the walker explains it; a violation valijson finds and the walker cannot
/// explain becomes demlab.validation.119. Defined in validate.cpp.
std::vector<Problem> schema_problems(std::string_view name, const nlohmann::json& document,
                                     const WalkContext& ctx);

}  // namespace demlab::spec::detail
