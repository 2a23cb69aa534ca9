#pragma once
// Stable problem codes used by demlabd (proto/problems.md: groups request, auth, resource,
// limits, system; the daemon's additions are marked).

namespace demlab::server::codes {

inline constexpr const char* malformed_json = "demlab.request.001";      // 400
inline constexpr const char* unsupported_media = "demlab.request.002";   // 415
inline constexpr const char* body_too_large = "demlab.request.003";      // 413
inline constexpr const char* bad_parameter = "demlab.request.004";       // 400
inline constexpr const char* method_not_allowed = "demlab.request.005";  // 405
inline constexpr const char* request_timeout = "demlab.request.007";     // 408 (service addition)
inline constexpr const char* header_too_large = "demlab.request.008";    // 431 (service addition)
inline constexpr const char* range_not_satisfiable = "demlab.request.009";  // 416 (addition)
inline constexpr const char* bad_http = "demlab.request.010";  // 400 malformed HTTP (addition)
inline constexpr const char* credentials_missing = "demlab.auth.001";       // 401
inline constexpr const char* credentials_invalid = "demlab.auth.002";       // 401
inline constexpr const char* forbidden = "demlab.auth.003";                 // 403
inline constexpr const char* not_found = "demlab.resource.001";             // 404
inline constexpr const char* conflict = "demlab.resource.002";              // 409
inline constexpr const char* gone = "demlab.resource.003";                  // 410
inline constexpr const char* idempotency_conflict = "demlab.resource.005";  // 422
inline constexpr const char* quota = "demlab.limits.005";                   // 429
inline constexpr const char* too_many_connections = "demlab.limits.006";    // 503 (addition)
inline constexpr const char* wall_time_exceeded = "demlab.limits.007";      // job error (addition)
inline constexpr const char* payload_too_large = "demlab.limits.008";       // 422 (addition)
inline constexpr const char* too_many_particles = "demlab.limits.002";      // 422
inline constexpr const char* campaign_too_large = "demlab.validation.301";  // 422
inline constexpr const char* internal = "demlab.system.002";                // 500
inline constexpr const char* unavailable = "demlab.system.003";             // 503 draining
inline constexpr const char* io_error = "demlab.system.001";                // 500
inline constexpr const char* integrity = "demlab.system.006";        // 500 payload check (addition)
inline constexpr const char* daemon_restart = "demlab.system.007";   // job error (addition)
inline constexpr const char* not_implemented = "demlab.system.008";  // 501 (addition)
inline constexpr const char* cluster_submit = "demlab.system.009";   // job error (addition)
inline constexpr const char* node_failure = "demlab.system.010";     // job error (addition)

}  // namespace demlab::server::codes
