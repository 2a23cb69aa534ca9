#pragma once
// RFC 9457 problem+json replies with the stable service codes of proto/problems.md
// ("Service" section). Details never contain stack traces or server paths.

#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

#include "api/http_types.hpp"

namespace demlab::server::api {

/// The RFC 9457 object of problem() (detail and `extra` bounded), e.g. for a validation list.
nlohmann::json problem_object(int status, std::string_view code, const std::string& title,
                              const std::string& detail,
                              const nlohmann::json& extra = nlohmann::json::object());

/// Builds an application/problem+json response. `extra` members are merged into the body.
Response problem(int status, std::string_view code, const std::string& title,
                 const std::string& detail, const nlohmann::json& extra = nlohmann::json::object());

/// Problem for a list of validation problems from demlab::spec (status 422 unless the first
/// problem says otherwise).
Response validation_problem(const nlohmann::json& problems);

/// A JSON reply with Content-Type application/json.
Response json_reply(int status, const nlohmann::json& body);

/// 304 Not Modified for a conditional request whose If-None-Match holds `etag`.
Response not_modified(const std::string& etag);

}  // namespace demlab::server::api
