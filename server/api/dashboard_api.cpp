// The dashboard's static files. No authentication here: the page holds no data; everything it
// shows comes from /v1 with the user's token, so the server's rules decide what it sees.
#include "api/dashboard_api.hpp"

#include "api/problem.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

bool is_dashboard_path(const std::string& path) {
    return path == "/" || path == "/index.html" || path.starts_with("/assets/");
}

Response handle_dashboard(const Request& req, const std::string& path) {
    if (req.method != "GET" && req.method != "HEAD") {
        auto r = problem(405, spec::codes::method_not_allowed, "Method not allowed",
                         "allowed methods: GET, HEAD");
        r.set("Allow", "GET, HEAD");
        return r;
    }
    const std::string want = path == "/" ? "/index.html" : path;
    for (const auto& a : dashboard_assets()) {
        if (a.path != want) continue;
        Response r;
        // Names carry no hash, so browsers must revalidate; the ETag makes that a cheap 304.
        r.set("ETag", std::string(a.etag));
        r.set("Cache-Control", "no-cache");
        r.set("X-Content-Type-Options", "nosniff");
        if (want == "/index.html") {
            // The page may load nothing from elsewhere (the lab server may have no internet, and
            // a token is in the page); ECharts sets inline style attributes, hence 'unsafe-inline'
            // for styles only.
            r.set("Content-Security-Policy",
                  "default-src 'self'; img-src 'self' data: blob:; style-src 'self' "
                  "'unsafe-inline'; connect-src 'self'; frame-ancestors 'none'");
        }
        if (req.if_none_match(std::string(a.etag))) {
            r.status = 304;
            return r;
        }
        r.status = 200;
        r.set("Content-Type", std::string(a.content_type));
        r.body = std::string(a.body);
        return r;
    }
    return problem(404, spec::codes::not_found, "Not found", "no dashboard file at '" + path + "'");
}

}  // namespace demlab::server::api
