#include "api/problem.hpp"

#include "spec/codes.hpp"

namespace demlab::server::api {

namespace {
// A problem never echoes unbounded input: a 31 MB body came back whole inside a 422. Strings
// are cut to kMaxEcho bytes (on a UTF-8 boundary), arrays to kMaxItems entries, nesting to
// kMaxDepth levels; what was cut says so.
constexpr std::size_t kMaxEcho = 512, kMaxItems = 50;
constexpr int kMaxDepth = 8;

std::string cut(const std::string& s) {
    if (s.size() <= kMaxEcho) return s;
    std::size_t n = kMaxEcho;
    while (n > 0 && (static_cast<unsigned char>(s[n]) & 0xC0) == 0x80) --n;
    std::string out = s.substr(0, n);
    out += "… (";
    out += std::to_string(s.size());
    out += " bytes)";
    return out;
}

nlohmann::json bounded(const nlohmann::json& v, int depth) {
    if (v.is_string()) return cut(v.get<std::string>());
    if (!v.is_structured()) return v;
    if (depth >= kMaxDepth) return "(nested deeper than this)";
    nlohmann::json out = v.is_array() ? nlohmann::json::array() : nlohmann::json::object();
    std::size_t k = 0;
    for (auto it = v.begin(); it != v.end(); ++it, ++k) {
        if (k == kMaxItems) {
            std::string more = std::to_string(v.size() - kMaxItems);
            more += " more";
            if (v.is_array())
                out.push_back(more);
            else
                out["…"] = more;
            break;
        }
        if (v.is_array())
            out.push_back(bounded(*it, depth + 1));
        else
            out[cut(it.key())] = bounded(*it, depth + 1);
    }
    return out;
}
}  // namespace

nlohmann::json problem_object(int status, std::string_view code, const std::string& title,
                              const std::string& detail, const nlohmann::json& extra) {
    std::string type = "urn:demlab:problem:";
    type += code;
    nlohmann::json body = {{"type", type},
                           {"title", title},
                           {"status", status},
                           {"detail", cut(detail)},
                           {"code", code}};
    for (const auto& [k, v] : extra.items()) body[k] = bounded(v, 0);
    return body;
}

Response problem(int status, std::string_view code, const std::string& title,
                 const std::string& detail, const nlohmann::json& extra) {
    const nlohmann::json body = problem_object(status, code, title, detail, extra);
    Response r;
    r.status = status;
    // Invalid UTF-8 from a request is replaced, not thrown on (it had reached the catch-all 500).
    r.body = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
    r.set("Content-Type", "application/problem+json");
    return r;
}

Response validation_problem(const nlohmann::json& problems) {
    int status = 422;
    std::string code(spec::codes::schema_violation);
    std::string detail = "the experiment does not satisfy the schema";
    if (!problems.empty() && problems[0].is_object()) {
        status = problems[0].value("status", 422);
        code = problems[0].value("code", code);
        detail = problems[0].value("detail", detail);
    }
    if (status < 400 || status > 499) status = 422;
    nlohmann::json extra = {{"errors", problems}};
    // The first problem's pointer at the top level too, as docs/api.md promises: a client can
    // point at the field without walking errors[].
    if (!problems.empty() && problems[0].is_object() && problems[0].contains("pointer"))
        extra["pointer"] = problems[0]["pointer"];
    return problem(status, code, "Invalid experiment", detail, extra);
}

Response not_modified(const std::string& etag) {
    Response r;
    r.status = 304;
    r.set("ETag", etag);
    return r;
}

Response json_reply(int status, const nlohmann::json& body) {
    Response r;
    r.status = status;
    r.body = body.dump();
    r.set("Content-Type", "application/json");
    return r;
}

}  // namespace demlab::server::api
