#pragma once
// A problem found in a request, shaped for RFC 9457 problem+json (see proto/schemas/
// problem.schema.json and the codes of proto/problems.md).

#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace demlab::spec {

/// One problem. `code` is a stable code of proto/problems.md; `pointer` the JSON pointer
/// (RFC 6901) of the offending field ("" = the whole document); `allowed` the allowed range,
/// values or type as text; `detail` a sentence naming the field, the value and the allowed range.
struct Problem {
    std::string code;
    std::string pointer;
    std::string title;
    std::string detail;
    nlohmann::json value;  ///< the offending value (null when the field is missing)
    std::string allowed;
    int status = 422;             ///< HTTP status
    std::vector<Problem> errors;  ///< nested problems (a campaign member's own problems)
};

/// A problem with title and status taken from the code catalogue (codes.hpp).
Problem make_problem(std::string_view code, std::string pointer, std::string detail,
                     nlohmann::json value = nullptr, std::string allowed = {});

/// RFC 9457 members: type ("urn:demlab:problem:<code>"), title, status, detail, plus the
/// extension members code, pointer, value (when not null), allowed (when not empty) and errors
/// (when not empty). `instance` is left to the caller (it is the request path).
void to_json(nlohmann::json& j, const Problem& p);

/// Problem+json body for a list of problems: the first problem's members at the top level and,
/// when there are several, all of them under "errors". Precondition: problems is not empty.
nlohmann::json problems_to_json(const std::vector<Problem>& problems);

/// Thrown by functions that require a valid spec (canonicalize_experiment, parse_experiment)
/// when given an invalid one.
class SpecError : public std::invalid_argument {
  public:
    explicit SpecError(std::vector<Problem> problems);
    const std::vector<Problem>& problems() const { return problems_; }

  private:
    std::vector<Problem> problems_;
};

}  // namespace demlab::spec
