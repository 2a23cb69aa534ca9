#include "spec/canonical.hpp"

#include <algorithm>

#include "spec/problem.hpp"
#include "spec/schema_walk.hpp"
#include "spec/schemas.hpp"
#include "spec/sha256.hpp"
#include "spec/validate.hpp"

namespace demlab::spec {
namespace {

using json = nlohmann::json;

void write(const json& j, std::string& out) {
    switch (j.type()) {
        case json::value_t::object: {
            out += '{';
            bool first = true;
            for (auto it = j.begin(); it != j.end(); ++it) {  // std::map order: sorted keys
                if (!first) out += ',';
                first = false;
                out += json(it.key()).dump();
                out += ':';
                write(it.value(), out);
            }
            out += '}';
            break;
        }
        case json::value_t::array: {
            out += '[';
            for (std::size_t i = 0; i < j.size(); ++i) {
                if (i > 0) out += ',';
                write(j[i], out);
            }
            out += ']';
            break;
        }
        case json::value_t::number_float: {
            std::string s = detail::format_number(j.get<double>());
            if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // n: inf/nan (not JSON)
            out += s;
            break;
        }
        default:  // string, integer, unsigned, boolean, null
            out += j.dump();
            break;
    }
}

}  // namespace

namespace detail {

json canonical_from_valid(const json& request) {
    json canonical = request;
    const WalkContext ctx = experiment_context(canonical);
    fill_defaults(schema_json("experiment"), canonical, ctx);
    const json::json_pointer snapshots("/outputs/snapshots");
    if (canonical.contains(snapshots)) {
        json& list = canonical[snapshots];
        std::sort(list.begin(), list.end());
    }
    return canonical;
}

}  // namespace detail

json canonicalize_experiment(const json& request) {
    std::vector<Problem> problems = validate_experiment(request);
    if (!problems.empty()) throw SpecError(std::move(problems));
    return detail::canonical_from_valid(request);
}

std::string canonical_dump(const json& canonical) {
    std::string out;
    write(canonical, out);
    return out;
}

std::string spec_hash(const json& canonical) {
    json identity = canonical;
    detail::drop_late_defaults(schema_json("experiment"), identity);
    return sha256_hex(canonical_dump(identity));
}

}  // namespace demlab::spec
