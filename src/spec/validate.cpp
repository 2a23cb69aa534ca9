#include "spec/validate.hpp"

#include <cstdio>
#include <string>

#include "spec/codes.hpp"
#include "spec/experiment_spec.hpp"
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

// "paper_cell_height" is the law that makes the paper's cell 134 D50 high from the paper's range
// of diameters; on another range its mean d² may be out of the log-normal family's reach, and
// the name would not say what it is.
void check_sizes(const json& request, const json& schema, std::vector<Problem>& out) {
    if (!request.contains(json::json_pointer("/assembly/generate"))) return;
    const json sizes = effective_value(request, schema, "/assembly/generate/sizes");
    if (sizes != "paper_cell_height") return;
    for (const char* field : {"d_min", "d_max"}) {
        const std::string path = std::string("/assembly/generate/") + field;
        const json value = effective_value(request, schema, path);
        const json paper = effective_value(json::object(), schema, path);
        if (value == paper) continue;
        out.push_back(make_problem(codes::value_not_allowed, "/assembly/generate/sizes",
                                   "/assembly/generate/sizes: \"paper_cell_height\" is the paper's "
                                   "law for its diameters 0.45-1.40 D50, not for " +
                                       std::string(field) + " " + detail::value_text(value) +
                                       " (allowed: \"power_law\", or the default " + field + " " +
                                       detail::value_text(paper) + ")",
                                   sizes, "\"power_law\" with this " + std::string(field)));
        return;
    }
}

// A generated packing overlaps by about 0.8 D50 p0 / kn: below kn/p0 = 50 the overlaps (> 1.5 % of
// D50) fill the voids that the schema's void ratios need. Measured, 400 disks: at kn/p0 = 10
// compaction friction 0 .. 0.5 reaches e = -0.01 .. 0.03, at 30 0.10 .. 0.17, at 100 0.15 .. 0.24
// (docs/physics.md). Refused before any work instead of after eight compactions.
constexpr double kSoftestGeneratedKn = 50.0;

void check_generated_stiffness(const json& request, std::vector<Problem>& out) {
    const json::json_pointer kn_ptr("/material/stiffness/kn_over_p0");
    if (!request.contains(json::json_pointer("/assembly/generate")) || !request.contains(kn_ptr))
        return;
    const json& kn = request[kn_ptr];
    if (!kn.is_number() || kn.get<double>() >= kSoftestGeneratedKn) return;
    const std::string allowed = ">= 50 for a generated assembly";
    out.push_back(make_problem(
        codes::below_minimum, kn_ptr.to_string(),
        kn_ptr.to_string() + ": " + detail::value_text(kn) +
            " is too soft for a generated packing: its overlaps (about 0.8/kn of D50) leave no "
            "void ratio in 0.16..0.25 reachable (allowed >= 50 with assembly.generate; softer "
            "contacts only for an imported or stored assembly)",
        kn, allowed));
}

// The servo's per-step gain is servo_gain * time_step_fraction / kServoGainReferenceFraction
// (run::servo_gain_per_step): above 1 it would correct more than the whole stress error per step.
// (With accuracy the runner picks the step and caps the gain at 1; the schema says so.)
void check_servo_gain(const json& request, const json& schema, std::vector<Problem>& out) {
    if (request.contains("accuracy")) return;
    const json gain = effective_value(request, schema, "/numerics/servo_gain");
    const json fraction = effective_value(request, schema, "/numerics/time_step_fraction");
    if (!gain.is_number() || !fraction.is_number()) return;
    // Out of their own ranges the schema has said so already.
    if (gain.get<double>() > 1.0 || !(fraction.get<double>() > 0.0) ||
        fraction.get<double>() > 0.35)
        return;
    const double limit = kServoGainReferenceFraction / fraction.get<double>();
    if (gain.get<double>() <= limit * (1 + 1e-12)) return;
    char text[32];
    std::snprintf(text, sizeof text, "%.4g", limit);
    out.push_back(
        make_problem(codes::above_maximum, "/numerics/servo_gain",
                     "/numerics/servo_gain: " + detail::value_text(gain) +
                         " at time_step_fraction " + detail::value_text(fraction) +
                         " corrects more than the whole sigma22 error per step (allowed <= 0.1 / "
                         "time_step_fraction = " +
                         text + ")",
                     gain, std::string("<= ") + text));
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

// A Series IV control is either the hold (nothing moves) or the uniform part (dA alone), not both.
void check_increment_control(const json& request, std::vector<Problem>& out) {
    const json::json_pointer hold("/loading/increment/hold"),
        uniform("/loading/increment/uniform_control");
    if (!request.contains(hold) || !request.contains(uniform)) return;
    if (request[hold] != true || request[uniform] != true) return;
    out.push_back(make_problem(codes::choice_ambiguous, "/loading/increment/uniform_control",
                               "/loading/increment/uniform_control: true with hold true; a control "
                               "is one or the other (allowed: at most one of hold and "
                               "uniform_control true)",
                               request[uniform], "at most one of hold and uniform_control true"));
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

// With an accuracy target the runner picks the rate, the time step and the local damping from its
// calibration; a request that also fixes one of them would get a tolerance nobody checked.
void check_accuracy(const json& request, const detail::WalkContext& ctx,
                    std::vector<Problem>& out) {
    if (!request.contains("accuracy")) return;
    if (ctx.series && *ctx.series == "III")  // docs/accuracy.md: no calibration for Series III
        out.push_back(make_problem(codes::field_not_for_series, "/accuracy",
                                   "/accuracy: not calibrated for Series III (allowed: Series I, "
                                   "II, IV; give loading.rate and numerics instead)",
                                   request["accuracy"], "Series I, II, IV"));
    for (const char* p :
         {"/loading/rate", "/numerics/time_step_fraction", "/numerics/local_damping"}) {
        const json::json_pointer ptr(p);
        if (!request.contains(ptr)) continue;
        out.push_back(make_problem(codes::field_not_with_accuracy, p,
                                   std::string(p) +
                                       ": chosen by the runner when accuracy is given (allowed: "
                                       "omit it, or omit accuracy)",
                                   request[ptr], "omit it (accuracy chooses it)"));
    }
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
        check_sizes(request, schema, problems);
        check_generated_stiffness(request, problems);
        check_snapshots(request, schema, ctx, problems);
        check_accuracy(request, ctx, problems);
        check_servo_gain(request, schema, problems);
        check_void_cells(request, schema, problems);
        check_increment_control(request, problems);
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
