#include "spec/validate.hpp"

#include <string>

#include "spec/codes.hpp"
#include "spec/schema_walk.hpp"
#include "spec/schemas.hpp"
#include "spec/valijson_check.hpp"

namespace demlab::spec {
namespace {

using json = nlohmann::json;

/// Value at a pointer, or the schema default when the member is absent; null when neither.
json effective_value(const json& document, const json& schema, const std::string& pointer) {
    const json::json_pointer ptr(pointer);
    if (document.contains(ptr)) return document[ptr];
    // Walk the schema along the pointer's tokens through "properties" (and oneOf branches).
    const json* node = &schema;
    std::string rest = pointer;
    while (!rest.empty()) {
        const std::size_t next = rest.find('/', 1);
        const std::string token =
            rest.substr(1, next == std::string::npos ? std::string::npos : next - 1);
        rest = next == std::string::npos ? "" : rest.substr(next);
        const json* found = nullptr;
        if (node->contains("properties") && (*node)["properties"].contains(token)) {
            found = &(*node)["properties"][token];
        } else if (node->contains("oneOf")) {
            for (const auto& branch : (*node)["oneOf"]) {
                if (branch.contains("properties") && branch["properties"].contains(token)) {
                    found = &branch["properties"][token];
                }
            }
        }
        if (found == nullptr) return nullptr;
        node = found;
    }
    return node->contains("default") ? (*node)["default"] : json();
}

void check_diameters(const json& request, const json& schema, std::vector<Problem>& out) {
    if (!request.contains(json::json_pointer("/assembly/generate"))) return;
    const json d_min = effective_value(request, schema, "/assembly/generate/d_min");
    const json d_max = effective_value(request, schema, "/assembly/generate/d_max");
    if (!d_min.is_number() || !d_max.is_number()) return;
    if (d_min.get<double>() < d_max.get<double>()) return;
    const std::string allowed = "below d_max (" + detail::value_text(d_max) + ")";
    out.push_back(make_problem(codes::diameter_order, "/assembly/generate/d_min",
                               "/assembly/generate/d_min: " + detail::value_text(d_min) +
                                   " is not below d_max " + detail::value_text(d_max) +
                                   " (allowed d_min < d_max)",
                               d_min, allowed));
}

void check_snapshots(const json& request, const json& schema, const detail::WalkContext& ctx,
                     std::vector<Problem>& out) {
    const json::json_pointer ptr("/outputs/snapshots");
    if (!ctx.series || !request.contains(ptr) || !request[ptr].is_array()) return;
    double limit = 0;
    std::string what;
    if (*ctx.series == "IV") {
        const json gamma_o = effective_value(request, schema, "/loading/gamma_o");
        const json size = effective_value(request, schema, "/loading/increment/size");
        if (!gamma_o.is_number() || !size.is_number()) return;
        limit = gamma_o.get<double>() + size.get<double>();
        what = "gamma_o + increment.size";
    } else {
        const json gamma_max = effective_value(request, schema, "/loading/gamma_max");
        if (!gamma_max.is_number()) return;
        limit = gamma_max.get<double>();
        what = "gamma_max";
    }
    const json& snapshots = request[ptr];
    for (std::size_t i = 0; i < snapshots.size(); ++i) {
        if (!snapshots[i].is_number() || snapshots[i].get<double>() <= limit) continue;
        const std::string p = "/outputs/snapshots/" + std::to_string(i);
        const std::string allowed = "0.." + detail::format_number(limit) + " (" + what + ")";
        out.push_back(make_problem(codes::snapshot_beyond_loading, p,
                                   p + ": strain " + detail::value_text(snapshots[i]) +
                                       " is beyond the loading, which ends at " + what + " = " +
                                       detail::format_number(limit) + " (allowed " + allowed + ")",
                                   snapshots[i], allowed));
    }
}

// Void cells start at the snapshots' strains: asking for them without a snapshot records nothing.
void check_void_cells(const json& request, const json& schema, std::vector<Problem>& out) {
    const json on = effective_value(request, schema, "/outputs/void_cells");
    const json snapshots = effective_value(request, schema, "/outputs/snapshots");
    if (!on.is_boolean() || !on.get<bool>() || !snapshots.is_array() || !snapshots.empty()) return;
    out.push_back(make_problem(codes::void_cells_without_snapshots, "/outputs/void_cells",
                               "/outputs/void_cells: true with no outputs.snapshots; void cells "
                               "are measured from the snapshots' strains (allowed: give "
                               "outputs.snapshots, or false)",
                               on, "outputs.snapshots non-empty, or false"));
}

// With an accuracy target the runner picks the rate and the time step from its calibration, which
// was measured at the default local damping; a request that also fixes the rate or the time step,
// or another damping, would get a tolerance nobody checked. (The canonical form fills the
// damping's default, so only another value is refused.)
void check_accuracy(const json& request, const json& schema, const detail::WalkContext& ctx,
                    std::vector<Problem>& out) {
    if (!request.contains("accuracy")) return;
    if (ctx.series && *ctx.series == "III")  // docs/accuracy.md: no calibration for Series III
        out.push_back(make_problem(codes::field_not_for_series, "/accuracy",
                                   "/accuracy: not calibrated for Series III (allowed: Series I, "
                                   "II, IV; give loading.rate and numerics instead)",
                                   request["accuracy"], "Series I, II, IV"));
    for (const char* p : {"/loading/rate", "/numerics/time_step_fraction"}) {
        const json::json_pointer ptr(p);
        if (!request.contains(ptr)) continue;
        out.push_back(make_problem(codes::field_not_with_accuracy, p,
                                   std::string(p) +
                                       ": chosen by the runner when accuracy is given (allowed: "
                                       "omit it, or omit accuracy)",
                                   request[ptr], "omit it (accuracy chooses it)"));
    }
    const char* damping = "/numerics/local_damping";
    const json::json_pointer dptr(damping);
    const json default_damping = effective_value(json::object(), schema, damping);
    if (request.contains(dptr) && request[dptr] != default_damping)
        out.push_back(make_problem(codes::field_not_with_accuracy, damping,
                                   std::string(damping) + ": " + detail::value_text(request[dptr]) +
                                       " with accuracy; the calibration holds for the default " +
                                       detail::value_text(default_damping) +
                                       " only (allowed: the default, or omit accuracy)",
                                   request[dptr],
                                   "the default " + detail::value_text(default_damping)));
}

}  // namespace

namespace detail {

std::vector<Problem> schema_problems(std::string_view name, const json& document,
                                     const WalkContext& ctx) {
    std::vector<Problem> problems;
    check(schema_json(name), document, "", ctx, problems);

    if (problems.empty()) {
        if (const auto error = valijson_first_error(name, document)) {
            // The walker should explain every schema violation; this keeps a gap visible.
            const std::string& pointer = error->first;
            problems.push_back(make_problem(
                codes::schema_violation, pointer,
                (pointer.empty() ? "request" : pointer) + ": " + error->second, nullptr, ""));
        }
    }
    return problems;
}

}  // namespace detail

std::vector<Problem> validate_experiment(const json& request) {
    const detail::WalkContext ctx = detail::experiment_context(request);
    std::vector<Problem> problems = detail::schema_problems("experiment", request, ctx);
    if (request.is_object()) {
        const json& schema = schema_json("experiment");
        check_diameters(request, schema, problems);
        check_snapshots(request, schema, ctx, problems);
        check_accuracy(request, schema, ctx, problems);
        check_void_cells(request, schema, problems);
    }
    return problems;
}

std::optional<json> parse_request(std::string_view text, std::vector<Problem>& problems) {
    try {
        return json::parse(text);
    } catch (const json::parse_error& e) {
        problems.push_back(make_problem(
            codes::malformed_json, "",
            "request: malformed JSON at byte " + std::to_string(e.byte) + ": " + e.what(), nullptr,
            "a JSON document (RFC 8259)"));
        return std::nullopt;
    }
}

}  // namespace demlab::spec
