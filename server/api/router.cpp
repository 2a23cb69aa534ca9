#include "api/router.hpp"

#include <chrono>
#include <vector>

#include "api/dashboard_api.hpp"
#include "api/problem.hpp"
#include "common/log.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

namespace {

std::vector<std::string> split_path(const std::string& path) {
    std::vector<std::string> out;
    std::size_t start = 1;
    while (start <= path.size()) {
        auto slash = path.find('/', start);
        if (slash == std::string::npos) slash = path.size();
        out.push_back(path.substr(start, slash - start));
        start = slash + 1;
    }
    return out;
}

/// Bearer-token authentication; with no users configured every request is "local".
std::optional<Caller> authenticate(const Request& req, Services& svc, Response& err) {
    if (svc.catalog.active_user_count() == 0) return Caller{"local", true, {}};
    std::string auth = req.header("Authorization");
    const std::string prefix = "Bearer ";
    if (auth.size() <= prefix.size() || !iequals(auth.substr(0, prefix.size()), prefix)) {
        err = problem(401, spec::codes::auth_missing, "Authentication required",
                      "send 'Authorization: Bearer <token>' (tokens come from 'demlabd user add')");
        err.set("WWW-Authenticate", "Bearer realm=\"demlab\"");
        return std::nullopt;
    }
    const std::string token_sha256 = sha256_hex(auth.substr(prefix.size()));
    auto user = svc.catalog.user_by_token_hash(token_sha256);
    if (!user || (user->expires_at && *user->expires_at <= now_ms())) {
        err = problem(401, spec::codes::auth_invalid, "Invalid token",
                      user ? "the bearer token expired at " + rfc3339(*user->expires_at) +
                                 "; ask an admin for a new one ('demlabd user add'), or rotate "
                                 "tokens before they expire ('demlab token rotate')"
                           : std::string("the bearer token is unknown or revoked"));
        err.set("WWW-Authenticate", "Bearer realm=\"demlab\", error=\"invalid_token\"");
        return std::nullopt;
    }
    return Caller{user->name, user->role == "admin", token_sha256};
}

Response not_found(const std::string& path) {
    return problem(404, spec::codes::not_found, "Not found", "no resource at '" + path + "'");
}

Response method_not_allowed(const std::string& allowed) {
    auto r = problem(405, spec::codes::method_not_allowed, "Method not allowed",
                     "allowed methods: " + allowed);
    r.set("Allow", allowed);
    return r;
}

Response dispatch(const Request& req, Services& svc, std::string& route_name) {
    auto t = parse_target(req.target);
    if (!t) {
        route_name = "invalid";
        return problem(400, spec::codes::malformed_http, "Bad request target",
                       "the request target has an invalid percent-encoding");
    }
    auto seg = split_path(t->path);
    const std::string& m = req.method;
    if (is_dashboard_path(t->path)) {
        route_name = t->path.starts_with("/assets/") ? "/assets/{file}" : "/";
        return handle_dashboard(req, t->path);
    }
    if (seg.empty() || seg[0] != "v1") {
        route_name = "unknown";
        return not_found(t->path);
    }
    // Public endpoints.
    if (seg.size() == 2 && seg[1] == "health") {
        route_name = "/v1/health";
        return m == "GET" ? handle_health(svc) : method_not_allowed("GET");
    }
    if (seg.size() == 2 && seg[1] == "openapi.json") {
        route_name = "/v1/openapi.json";
        return m == "GET" ? handle_openapi() : method_not_allowed("GET");
    }
    if (seg.size() == 2 && seg[1] == "metrics") {
        route_name = "/v1/metrics";
        return m == "GET" ? handle_metrics(svc) : method_not_allowed("GET");
    }
    Response err;
    auto who = authenticate(req, svc, err);
    if (!who) {
        route_name = "auth";
        return err;
    }
    if (seg.size() == 3 && seg[1] == "tokens" && seg[2] == "rotate") {
        route_name = "/v1/tokens/rotate";
        return m == "POST" ? handle_rotate_token(svc, *who) : method_not_allowed("POST");
    }
    if (seg.size() == 2 && seg[1] == "jobs") {
        route_name = "/v1/jobs";
        if (m == "POST") return handle_submit(req, *t, svc, *who);
        if (m == "GET") return handle_list_jobs(req, *t, svc, *who);
        return method_not_allowed("GET, POST");
    }
    if (seg.size() == 3 && seg[1] == "jobs") {
        route_name = "/v1/jobs/{id}";
        if (m == "GET") return handle_get_job(req, seg[2], svc, *who);
        if (m == "DELETE") return handle_cancel(seg[2], svc, *who);
        return method_not_allowed("GET, DELETE");
    }
    if (seg.size() == 4 && seg[1] == "jobs" && seg[3] == "pin") {
        route_name = "/v1/jobs/{id}/pin";
        if (m == "POST" || m == "DELETE") return handle_pin(seg[2], m == "POST", svc, *who);
        return method_not_allowed("POST, DELETE");
    }
    if (seg.size() == 4 && seg[1] == "jobs" && seg[3] == "events") {
        route_name = "/v1/jobs/{id}/events";
        return m == "GET" ? handle_events(req, *t, seg[2], svc, *who) : method_not_allowed("GET");
    }
    if (seg.size() == 3 && seg[1] == "results") {
        route_name = "/v1/results/{id}";
        return m == "GET" ? handle_result(seg[2], svc, *who) : method_not_allowed("GET");
    }
    if (seg.size() == 4 && seg[1] == "results" && seg[3] == "payload") {
        route_name = "/v1/results/{id}/payload";
        return m == "GET" || m == "HEAD" ? handle_payload(req, seg[2], svc, *who)
                                         : method_not_allowed("GET, HEAD");
    }
    if ((seg.size() == 4 || (seg.size() == 5 && seg[4].empty())) && seg[1] == "results" &&
        seg[3] == "data") {
        route_name = "/v1/results/{id}/data";
        return m == "GET" ? handle_data_list(seg[2], svc, *who) : method_not_allowed("GET");
    }
    if (seg.size() >= 5 && seg[1] == "results" && seg[3] == "data") {
        route_name = "/v1/results/{id}/data/{dataset}";
        std::string dataset;
        for (std::size_t i = 4; i < seg.size(); ++i) dataset += (i > 4 ? "/" : "") + seg[i];
        return m == "GET" ? handle_data(req, *t, seg[2], dataset, svc, *who)
                          : method_not_allowed("GET");
    }
    if (seg.size() == 3 && seg[1] == "campaigns") {
        route_name = "/v1/campaigns/{id}";
        return m == "GET" ? handle_campaign(seg[2], svc, *who) : method_not_allowed("GET");
    }
    if (seg.size() == 4 && seg[1] == "campaigns" && seg[3] == "analysis") {
        route_name = "/v1/campaigns/{id}/analysis";
        return m == "GET" ? handle_campaign_analysis(req, seg[2], svc, *who)
                          : method_not_allowed("GET");
    }
    if (seg.size() == 2 && seg[1] == "assemblies") {
        route_name = "/v1/assemblies";
        return m == "GET" ? handle_assemblies(svc) : method_not_allowed("GET");
    }
    route_name = "unknown";
    return not_found(t->path);
}

}  // namespace

bool may_read(const Services& svc, const Caller& who, const std::string& owner) {
    return !svc.config.visibility_own || who.admin || who.name == owner;
}

Response route(const Request& req, Services& svc) {
    auto t0 = std::chrono::steady_clock::now();
    std::string route_name;
    Response r;
    try {
        r = dispatch(req, svc, route_name);
    } catch (const std::exception& e) {
        // Never leak internals: log the detail, answer with a stable code.
        log::error("http.internal_error", e.what(), {}, spec::codes::internal_error,
                   {{"method", req.method}, {"route", route_name}});
        r = problem(500, spec::codes::internal_error, "Internal error",
                    "the server could not complete the request; see the daemon log");
    }
    r.route = route_name;
    double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    svc.metrics.observe_request(route_name, req.method, r.status, dt);
    if (log::enabled(log::Level::debug)) {
        log::debug("http.request", "", {}, {},
                   {{"method", req.method},
                    {"route", route_name},
                    {"status", r.status},
                    {"duration_s", dt}});
    }
    return r;
}

}  // namespace demlab::server::api
