#include "spec/problem.hpp"

#include "spec/codes.hpp"

namespace demlab::spec {

Problem make_problem(std::string_view code, std::string pointer, std::string detail,
                     nlohmann::json value, std::string allowed) {
    Problem p;
    p.code = std::string(code);
    p.pointer = std::move(pointer);
    p.detail = std::move(detail);
    p.value = std::move(value);
    p.allowed = std::move(allowed);
    if (const codes::CodeInfo* info = codes::find(code)) {
        p.title = std::string(info->title);
        p.status = info->status;
    } else {
        // An unlisted code is a programming error; keep the problem usable anyway.
        p.title = "Error";
        p.status = 500;
    }
    return p;
}

void to_json(nlohmann::json& j, const Problem& p) {
    j = nlohmann::json::object();
    j["type"] = "urn:demlab:problem:" + p.code;
    j["title"] = p.title;
    j["status"] = p.status;
    if (!p.detail.empty()) j["detail"] = p.detail;
    j["code"] = p.code;
    j["pointer"] = p.pointer;
    if (!p.value.is_null()) j["value"] = p.value;
    if (!p.allowed.empty()) j["allowed"] = p.allowed;
    if (!p.errors.empty()) j["errors"] = p.errors;
}

nlohmann::json problems_to_json(const std::vector<Problem>& problems) {
    nlohmann::json j = problems.at(0);
    if (problems.size() > 1) j["errors"] = problems;
    return j;
}

namespace {
std::string summarise(const std::vector<Problem>& problems) {
    if (problems.empty()) return "invalid experiment spec";
    std::string s = problems.front().code + ": " + problems.front().detail;
    if (problems.size() > 1) s += " (and " + std::to_string(problems.size() - 1) + " more)";
    return s;
}
}  // namespace

SpecError::SpecError(std::vector<Problem> problems)
    : std::invalid_argument(summarise(problems)), problems_(std::move(problems)) {}

}  // namespace demlab::spec
