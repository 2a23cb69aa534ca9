#include "spec/schema_walk.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "spec/codes.hpp"
#include "spec/pattern.hpp"
#include "spec/series.hpp"

namespace demlab::spec::detail {
namespace {

using json = nlohmann::json;

bool type_matches(std::string_view type, const json& v) {
    if (type == "object") return v.is_object();
    if (type == "array") return v.is_array();
    if (type == "string") return v.is_string();
    if (type == "boolean") return v.is_boolean();
    if (type == "integer") return v.is_number_integer();  // 8.0 is not an integer (as valijson)
    if (type == "number") return v.is_number();
    if (type == "null") return v.is_null();
    return true;
}

std::string type_name(const json& v) {
    if (v.is_number_integer()) return "integer";
    if (v.is_number()) return "number";
    return v.type_name();  // object, array, string, boolean, null
}

std::string where(const std::string& pointer) { return pointer.empty() ? "request" : pointer; }

std::string join_keys(const json& object_or_array, std::string_view sep = ", ") {
    std::string s;
    auto add = [&](const std::string& k) {
        if (!s.empty()) s += sep;
        s += k;
    };
    if (object_or_array.is_object()) {
        for (const auto& [k, unused] : object_or_array.items()) add(k);
    } else {
        for (const auto& k : object_or_array) add(k.is_string() ? k.get<std::string>() : k.dump());
    }
    return s;
}

/// The keys a oneOf chooses between (each branch requires one key).
std::vector<std::string> choice_keys(const json& one_of) {
    std::vector<std::string> keys;
    for (const auto& branch : one_of)
        keys.push_back(branch.at("required").at(0).get<std::string>());
    return keys;
}

std::string join(const std::vector<std::string>& items, std::string_view sep) {
    std::string s;
    for (const auto& item : items) {
        if (!s.empty()) s += sep;
        s += item;
    }
    return s;
}

bool list_contains(const json& list, const json& item) {
    return std::find(list.begin(), list.end(), item) != list.end();
}

std::size_t utf8_length(const std::string& s) {
    return static_cast<std::size_t>(std::count_if(
        s.begin(), s.end(), [](char c) { return (static_cast<unsigned char>(c) & 0xC0) != 0x80; }));
}

void add(std::vector<Problem>& out, std::string_view code, const std::string& pointer,
         std::string detail, const json& value, std::string allowed) {
    out.push_back(make_problem(code, pointer, std::move(detail), value_for_problem(value),
                               std::move(allowed)));
}

bool allowed_in_context(const json& ps, const WalkContext& ctx);
bool omitted_by_unless(const json& ps, const WalkContext& ctx);

void check_range(const json& schema, const json& value, const std::string& pointer,
                 std::vector<Problem>& out) {
    const double x = value.get<double>();
    // The texts are built only for a value out of range: accepted specs are the common case.
    auto v = [&] { return value_text(value); };
    auto range = [&] { return range_text(schema); };
    auto tail = [&] { return " (allowed " + range_text(schema) + ")"; };
    if (schema.contains("minimum") && x < schema["minimum"].get<double>()) {
        add(out, codes::below_minimum, pointer,
            where(pointer) + ": " + v() + " is below the minimum " +
                format_number(schema["minimum"].get<double>()) + tail(),
            value, range());
    } else if (schema.contains("exclusiveMinimum") &&
               x <= schema["exclusiveMinimum"].get<double>()) {
        add(out, codes::below_minimum, pointer,
            where(pointer) + ": " + v() + " is not above the exclusive minimum " +
                format_number(schema["exclusiveMinimum"].get<double>()) + tail(),
            value, range());
    }
    if (schema.contains("maximum") && x > schema["maximum"].get<double>()) {
        add(out, codes::above_maximum, pointer,
            where(pointer) + ": " + v() + " is above the maximum " +
                format_number(schema["maximum"].get<double>()) + tail(),
            value, range());
    } else if (schema.contains("exclusiveMaximum") &&
               x >= schema["exclusiveMaximum"].get<double>()) {
        add(out, codes::above_maximum, pointer,
            where(pointer) + ": " + v() + " is not below the exclusive maximum " +
                format_number(schema["exclusiveMaximum"].get<double>()) + tail(),
            value, range());
    }
}

void check_string(const json& schema, const json& value, const std::string& pointer,
                  std::vector<Problem>& out) {
    const std::string& s = value.get_ref<const std::string&>();
    const std::size_t length = utf8_length(s);
    auto expected = [&] { return expectation_text(schema); };  // only for a problem
    if (schema.contains("minLength") && length < schema["minLength"].get<std::size_t>()) {
        add(out, codes::string_length, pointer,
            where(pointer) + ": the string has " + std::to_string(length) +
                " characters, fewer than the minimum " + schema["minLength"].dump() + " (allowed " +
                expected() + ")",
            value, expected());
    }
    if (schema.contains("maxLength") && length > schema["maxLength"].get<std::size_t>()) {
        add(out, codes::string_length, pointer,
            where(pointer) + ": the string has " + std::to_string(length) +
                " characters, more than the maximum " + schema["maxLength"].dump() + " (allowed " +
                expected() + ")",
            value, expected());
    }
    if (schema.contains("pattern")) {
        if (!matches_pattern(schema["pattern"].get<std::string>(), s)) {
            add(out, codes::string_format, pointer,
                where(pointer) + ": " + value_text(value) +
                    " does not have the required form (allowed " + expected() + ")",
                value, expected());
        }
    }
}

void check_array(const json& schema, const json& value, const std::string& pointer,
                 const WalkContext& ctx, std::vector<Problem>& out) {
    auto expected = [&] { return expectation_text(schema); };  // only for a problem
    const std::size_t count = value.size();
    if (schema.contains("minItems") && count < schema["minItems"].get<std::size_t>()) {
        add(out, codes::item_count, pointer,
            where(pointer) + ": " + std::to_string(count) + " items, fewer than the minimum " +
                schema["minItems"].dump() + " (allowed " + expected() + ")",
            json(count), expected());
    }
    if (schema.contains("maxItems") && count > schema["maxItems"].get<std::size_t>()) {
        add(out, codes::item_count, pointer,
            where(pointer) + ": " + std::to_string(count) + " items, more than the maximum " +
                schema["maxItems"].dump() + " (allowed " + expected() + ")",
            json(count), expected());
    }
    if (schema.value("uniqueItems", false)) {
        for (std::size_t j = 1; j < count; ++j) {
            for (std::size_t i = 0; i < j; ++i) {
                if (value[i] == value[j]) {
                    const std::string p = pointer + "/" + std::to_string(j);
                    add(out, codes::duplicate_items, p,
                        p + ": " + value_text(value[j]) + " repeats item " + std::to_string(i) +
                            " (allowed " + expected() + ")",
                        value[j], expected());
                    i = j;  // report each duplicate once
                }
            }
        }
    }
    if (schema.contains("items")) {
        for (std::size_t i = 0; i < count; ++i) {
            check(schema["items"], value[i], pointer + "/" + std::to_string(i), ctx, out);
        }
    }
}

void report_unknown(const std::string& pointer, const std::string& key, const json& value,
                    const std::string& allowed_fields, std::vector<Problem>& out) {
    const std::string p = pointer + "/" + escape_token(key);
    add(out, codes::unknown_field, p,
        p + ": unknown field (allowed fields: " + allowed_fields + ")", value,
        "fields " + allowed_fields);
}

void check_object(const json& schema, const json& value, const std::string& pointer,
                  const WalkContext& ctx, std::vector<Problem>& out) {
    static const json k_empty = json::object();
    const json& props = schema.contains("properties") ? schema["properties"] : k_empty;

    if (schema.contains("required")) {
        for (const auto& r : schema["required"]) {
            const std::string key = r.get<std::string>();
            if (value.contains(key)) continue;
            const std::string p = pointer + "/" + escape_token(key);
            const std::string expected = props.contains(key) ? expectation_text(props[key]) : "";
            add(out, codes::required_missing, p,
                p + ": required field is missing (allowed " + expected + ")", nullptr, expected);
        }
    }
    if (ctx.series) {
        for (const auto& [key, ps] : props.items()) {
            if (!ps.contains("x-required-series") || value.contains(key)) continue;
            if (!list_contains(ps["x-required-series"], *ctx.series)) continue;
            const std::string p = pointer + "/" + escape_token(key);
            add(out, codes::field_required_for_series, p,
                p + ": required for Series " + *ctx.series + " (allowed " + expectation_text(ps) +
                    ")",
                nullptr, expectation_text(ps));
        }
    }
    if (schema.contains("minProperties") &&
        value.size() < schema["minProperties"].get<std::size_t>()) {
        add(out, codes::item_count, pointer,
            where(pointer) + ": " + std::to_string(value.size()) +
                " members, fewer than the minimum " + schema["minProperties"].dump(),
            json(value.size()), "at least " + schema["minProperties"].dump() + " members");
    }

    // An absent object member with a default is checked as its default: a series rule inside it
    // (x-required-series) must fire even when the whole object is left out.
    for (const auto& [key, ps] : props.items()) {
        if (value.contains(key) || !ps.contains("default") || !ps["default"].is_object()) continue;
        if (!allowed_in_context(ps, ctx) || omitted_by_unless(ps, ctx)) continue;
        check(ps, ps["default"], pointer + "/" + escape_token(key), ctx, out);
    }

    const json* additional =
        schema.contains("additionalProperties") ? &schema["additionalProperties"] : nullptr;
    for (const auto& [key, member] : value.items()) {
        const std::string p = pointer + "/" + escape_token(key);
        if (schema.contains("propertyNames")) {
            const std::size_t before = out.size();
            check(schema["propertyNames"], json(key), p, ctx, out);
            if (out.size() != before) continue;
        }
        if (props.contains(key)) {
            const json& ps = props[key];
            if (ps.contains("x-series") && ctx.series &&
                !list_contains(ps["x-series"], *ctx.series)) {
                const std::string allowed = "only with Series " + join_keys(ps["x-series"], "/");
                add(out, codes::field_not_for_series, p,
                    p + ": not used by Series " + *ctx.series + " (allowed " + allowed + ")",
                    member, allowed);
                continue;
            }
            if (ps.contains("x-conditions") && ctx.condition &&
                !list_contains(ps["x-conditions"], *ctx.condition)) {
                const std::string allowed =
                    "only with loading.condition " + join_keys(ps["x-conditions"], " or ");
                add(out, codes::field_not_for_condition, p,
                    p + ": not used by condition " + std::to_string(*ctx.condition) + " (allowed " +
                        allowed + ")",
                    member, allowed);
                continue;
            }
            check(ps, member, p, ctx, out);
        } else if (additional && additional->is_boolean() && !additional->get<bool>()) {
            report_unknown(pointer, key, member, join_keys(props), out);
        } else if (additional && additional->is_object()) {
            check(*additional, member, p, ctx, out);
        }
    }
}

void check_one_of(const json& schema, const json& value, const std::string& pointer,
                  const WalkContext& ctx, std::vector<Problem>& out) {
    const json& branches = schema["oneOf"];
    const std::vector<std::string> keys = choice_keys(branches);
    std::vector<std::size_t> present;
    for (std::size_t i = 0; i < keys.size(); ++i) {
        if (value.contains(keys[i])) present.push_back(i);
    }
    if (present.size() == 1) {
        check(branches[present[0]], value, pointer, ctx, out);
        return;
    }
    const std::string choices = join(keys, ", ");
    for (const auto& [key, member] : value.items()) {
        if (std::find(keys.begin(), keys.end(), key) == keys.end()) {
            report_unknown(pointer, key, member, choices, out);
        }
    }
    const std::string allowed = "exactly one of: " + choices;
    if (present.empty()) {
        add(out, codes::choice_missing, pointer,
            where(pointer) + ": exactly one of " + choices + " is required, none given", value,
            allowed);
    } else {
        std::vector<std::string> given;
        for (std::size_t i : present) given.push_back(keys[i]);
        add(out, codes::choice_ambiguous, pointer,
            where(pointer) + ": only one of " + choices + " may be given, got " +
                join(given, " and "),
            value, allowed);
    }
}

bool allowed_in_context(const json& ps, const WalkContext& ctx) {
    if (ps.contains("x-series") && !(ctx.series && list_contains(ps["x-series"], *ctx.series))) {
        return false;
    }
    if (ps.contains("x-conditions") &&
        !(ctx.condition && list_contains(ps["x-conditions"], *ctx.condition))) {
        return false;
    }
    return true;
}

bool omitted_by_unless(const json& ps, const WalkContext& ctx) {
    if (!ps.contains("x-unless") || ctx.root == nullptr) return false;
    return ctx.root->contains(json::json_pointer(ps["x-unless"].get<std::string>()));
}

}  // namespace

WalkContext experiment_context(const json& root) {
    WalkContext ctx;
    ctx.root = &root;
    if (!root.is_object()) return ctx;
    const auto series = root.find("series");
    if (series != root.end() && series->is_string()) {
        const std::string s = series->get<std::string>();
        if (series_named(s)) ctx.series = s;
    }
    if (ctx.series == "IV" && root.contains("loading") && root["loading"].is_object()) {
        const json& loading = root["loading"];
        const auto c = loading.find("condition");
        if (c != loading.end() && c->is_number_integer()) {
            const std::int64_t v = c->get<std::int64_t>();
            if (v >= 1 && v <= 5) ctx.condition = v;
        }
    }
    return ctx;
}

void check(const json& schema, const json& value, const std::string& pointer,
           const WalkContext& ctx, std::vector<Problem>& out) {
    if (schema.contains("type")) {
        const std::string type = schema["type"].get<std::string>();
        if (!type_matches(type, value)) {
            const std::string expected = expectation_text(schema);
            add(out, codes::wrong_type, pointer,
                where(pointer) + ": expected " + expected + ", got " + type_name(value) + " " +
                    value_text(value),
                value, expected);
            return;
        }
    }
    if (schema.contains("const") && value != schema["const"]) {
        const std::string expected = expectation_text(schema);
        add(out, codes::value_not_allowed, pointer,
            where(pointer) + ": " + value_text(value) + " is not allowed (allowed " + expected +
                ")",
            value, expected);
        return;
    }
    if (schema.contains("enum") && !list_contains(schema["enum"], value)) {
        const std::string expected = expectation_text(schema);
        add(out, codes::value_not_allowed, pointer,
            where(pointer) + ": " + value_text(value) + " is not allowed (allowed " + expected +
                ")",
            value, expected);
        return;
    }
    if (value.is_number()) check_range(schema, value, pointer, out);
    if (value.is_string()) check_string(schema, value, pointer, out);
    if (value.is_array()) check_array(schema, value, pointer, ctx, out);
    if (value.is_object()) {
        check_object(schema, value, pointer, ctx, out);
        if (schema.contains("oneOf")) check_one_of(schema, value, pointer, ctx, out);
    }
}

void fill_defaults(const json& schema, json& value, const WalkContext& ctx) {
    const std::string type = schema.value("type", "");
    if (type == "number" && value.is_number()) {
        double x = value.get<double>();
        if (x == 0.0) x = 0.0;  // -0.0 and 0.0 are the same spec
        value = x;
        return;
    }
    if (type == "integer" && value.is_number_integer()) {
        value = value.get<std::int64_t>();
        return;
    }
    if (value.is_array() && schema.contains("items")) {
        for (auto& item : value) fill_defaults(schema["items"], item, ctx);
        return;
    }
    if (!value.is_object()) return;
    if (schema.contains("oneOf")) {
        const json& branches = schema["oneOf"];
        const std::vector<std::string> keys = choice_keys(branches);
        for (std::size_t i = 0; i < keys.size(); ++i) {
            if (value.contains(keys[i])) {
                fill_defaults(branches[i], value, ctx);
                break;
            }
        }
    }
    if (!schema.contains("properties")) return;
    for (const auto& [key, ps] : schema["properties"].items()) {
        if (!allowed_in_context(ps, ctx)) continue;
        if (!value.contains(key)) {
            if (!ps.contains("default") || omitted_by_unless(ps, ctx)) continue;
            value[key] = ps["default"];
        }
        fill_defaults(ps, value[key], ctx);
    }
}

void drop_late_defaults(const json& schema, json& value) {
    if (value.is_array() && schema.contains("items")) {
        for (auto& item : value) drop_late_defaults(schema["items"], item);
        return;
    }
    if (!value.is_object()) return;
    if (schema.contains("oneOf"))
        for (const json& branch : schema["oneOf"]) drop_late_defaults(branch, value);
    if (!schema.contains("properties")) return;
    for (const auto& [key, ps] : schema["properties"].items()) {
        if (!value.contains(key)) continue;
        if (ps.contains("x-identity-omits") && json(value[key]) == ps["x-identity-omits"]) {
            value.erase(key);
            continue;
        }
        drop_late_defaults(ps, value[key]);
    }
}

std::string escape_token(std::string_view token) {
    std::string s;
    for (char c : token) {
        if (c == '~') {
            s += "~0";
        } else if (c == '/') {
            s += "~1";
        } else {
            s += c;
        }
    }
    return s;
}

std::string format_number(double x) {
    char buf[64];
    // Integral values below 1e15 in plain digits ("200000", not "2e+05"); otherwise the shortest
    // round-trip form. Both read back to the same double.
    const bool plain = x == std::trunc(x) && std::fabs(x) < 1e15;
    const auto result = plain ? std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::fixed)
                              : std::to_chars(buf, buf + sizeof(buf), x);
    return std::string(buf, result.ptr);
}

std::string range_text(const json& schema) {
    std::string lo, hi;
    bool lo_inclusive = true, hi_inclusive = true;
    if (schema.contains("minimum")) {
        lo = format_number(schema["minimum"].get<double>());
    } else if (schema.contains("exclusiveMinimum")) {
        lo = format_number(schema["exclusiveMinimum"].get<double>());
        lo_inclusive = false;
    }
    if (schema.contains("maximum")) {
        hi = format_number(schema["maximum"].get<double>());
    } else if (schema.contains("exclusiveMaximum")) {
        hi = format_number(schema["exclusiveMaximum"].get<double>());
        hi_inclusive = false;
    }
    if (!lo.empty() && !hi.empty() && lo_inclusive && hi_inclusive) return lo + ".." + hi;
    std::string s;
    if (!lo.empty()) s += (lo_inclusive ? ">= " : "> ") + lo;
    if (!hi.empty())
        s += (s.empty() ? "" : " and ") + std::string(hi_inclusive ? "<= " : "< ") + hi;
    return s;
}

std::string expectation_text(const json& schema) {
    if (schema.contains("oneOf")) {
        return "an object with exactly one of: " + join(choice_keys(schema["oneOf"]), ", ");
    }
    if (schema.contains("enum")) {
        std::string s;
        for (const auto& v : schema["enum"]) s += (s.empty() ? "" : ", ") + v.dump();
        return "one of " + s;
    }
    if (schema.contains("const")) return "only " + schema["const"].dump();
    const std::string type = schema.value("type", "");
    if (type == "integer" || type == "number") {
        const std::string range = range_text(schema);
        return (type == "integer" ? "an integer" : "a number") + (range.empty() ? "" : " " + range);
    }
    if (type == "string") {
        std::string s = "a string";
        if (schema.contains("minLength") && schema.contains("maxLength")) {
            s += " of " + schema["minLength"].dump() + " to " + schema["maxLength"].dump() +
                 " characters";
        } else if (schema.contains("maxLength")) {
            s += " of at most " + schema["maxLength"].dump() + " characters";
        }
        if (schema.contains("pattern")) s += " matching " + schema["pattern"].get<std::string>();
        return s;
    }
    if (type == "array") {
        std::string s = "an array";
        if (schema.contains("minItems") && schema.contains("maxItems")) {
            s += " of " + schema["minItems"].dump() + " to " + schema["maxItems"].dump() + " items";
        } else if (schema.contains("maxItems")) {
            s += " of at most " + schema["maxItems"].dump() + " items";
        }
        if (schema.value("uniqueItems", false)) s += " without duplicates";
        if (schema.contains("items")) s += ", each " + expectation_text(schema["items"]);
        return s;
    }
    if (type == "object") return "an object";
    if (type == "boolean") return "true or false";
    if (type == "null") return "null";
    return "any value";
}

std::string utf8_prefix(const std::string& s, std::size_t max_bytes) {
    if (s.size() <= max_bytes) return s;
    std::size_t n = max_bytes;
    // Never cut inside a multi-byte sequence: back up to the start of a code point.
    while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
    return s.substr(0, n) + "...";
}

std::string value_text(const json& value) {
    if (value.is_string())
        return json(utf8_prefix(value.get_ref<const std::string&>(), 60))
            .dump(-1, ' ', false, json::error_handler_t::replace);
    return utf8_prefix(value.dump(-1, ' ', false, json::error_handler_t::replace), 120);
}

json value_for_problem(const json& value) {
    if (value.is_string()) return utf8_prefix(value.get_ref<const std::string&>(), 200);
    return value;
}

}  // namespace demlab::spec::detail
