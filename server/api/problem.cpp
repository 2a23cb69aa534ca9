#include "api/problem.hpp"

namespace demlab::server::api {

Response problem(int status, const std::string& code, const std::string& title,
                 const std::string& detail, const nlohmann::json& extra) {
    nlohmann::json body = {{"type", "urn:demlab:problem:" + code},
                           {"title", title},
                           {"status", status},
                           {"detail", detail},
                           {"code", code}};
    for (const auto& [k, v] : extra.items()) body[k] = v;
    Response r;
    r.status = status;
    r.body = body.dump();
    r.set("Content-Type", "application/problem+json");
    return r;
}

Response validation_problem(const nlohmann::json& problems) {
    int status = 422;
    std::string code = "demlab.validation.119";
    std::string detail = "the experiment does not satisfy the schema";
    if (!problems.empty() && problems[0].is_object()) {
        status = problems[0].value("status", 422);
        code = problems[0].value("code", code);
        detail = problems[0].value("detail", detail);
    }
    if (status < 400 || status > 499) status = 422;
    return problem(status, code, "Invalid experiment", detail, {{"errors", problems}});
}

Response json_reply(int status, const nlohmann::json& body) {
    Response r;
    r.status = status;
    r.body = body.dump();
    r.set("Content-Type", "application/json");
    return r;
}

}  // namespace demlab::server::api
