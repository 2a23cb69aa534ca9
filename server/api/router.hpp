#pragma once
// The router: a pure function of (request, services) -> response. No sockets here; the
// session in http/server.cpp only reads, calls route(), and writes.

#include "api/http_types.hpp"
#include "api/services.hpp"

namespace demlab::server::api {

/// Caller identity after authentication.
struct Caller {
    std::string name;
    bool admin = false;
    std::string token_sha256;  ///< empty in quickstart mode (no tokens)
};

Response route(const Request& req, Services& svc);
/// POST /v1/tokens/rotate: the caller's token is replaced; the new one is in the answer, once.
Response handle_rotate_token(Services& svc, const Caller& who);

// Endpoint handlers (one file per resource), exposed for the router and tests.
Response handle_submit(const Request& req, const Target& t, Services& svc, const Caller& who);
Response handle_list_jobs(const Request& req, const Target& t, Services& svc, const Caller& who);
Response handle_get_job(const Request& req, const std::string& id, Services& svc,
                        const Caller& who);
Response handle_cancel(const std::string& id, Services& svc, const Caller& who);
/// POST (pin=true) / DELETE /v1/jobs/{id}/pin: owner only.
Response handle_pin(const std::string& id, bool pin, Services& svc, const Caller& who);
Response handle_events(const Request& req, const Target& t, const std::string& id, Services& svc,
                       const Caller& who);
Response handle_result(const std::string& id, Services& svc, const Caller& who);
Response handle_data(const Request& req, const Target& t, const std::string& id,
                     std::string dataset, Services& svc, const Caller& who);
Response handle_data_list(const std::string& id, Services& svc, const Caller& who);
Response handle_payload(const Request& req, const std::string& id, Services& svc,
                        const Caller& who);
Response handle_campaign(const std::string& id, Services& svc, const Caller& who);
Response handle_campaign_analysis(const Request& req, const std::string& id, Services& svc,
                                  const Caller& who);
Response handle_assemblies(Services& svc);
Response handle_health(Services& svc);
Response handle_metrics(Services& svc);
Response handle_openapi();

/// True if `who` may read `owner`'s jobs under the configured visibility.
bool may_read(const Services& svc, const Caller& who, const std::string& owner);

/// The embedded OpenAPI document (generated from proto/openapi.yaml at build time).
const std::string& openapi_json();

}  // namespace demlab::server::api
