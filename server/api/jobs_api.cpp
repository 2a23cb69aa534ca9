// Endpoints of the jobs resource: list, get, cancel, pin, events (submit_api.cpp submits).
#include "api/cursor.hpp"
#include "api/job_json.hpp"
#include "api/problem.hpp"
#include "api/query_params.hpp"
#include "api/router.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

using nlohmann::json;

Response handle_get_job(const Request& req, const std::string& id, Services& svc,
                        const Caller& who) {
    auto job = svc.catalog.get_job(id);
    if (!job || !may_read(svc, who, job->owner)) {
        return problem(404, spec::codes::not_found, "Job not found", "no job with id '" + id + "'");
    }
    std::string etag = "\"r" + std::to_string(job->revision) + "\"";
    if (req.if_none_match(etag)) return not_modified(etag);
    // The one job (not the listing) carries the canonical spec it runs, defaults filled in.
    auto body = job_to_json(*job);
    body["spec"] = nlohmann::json::parse(job->spec, nullptr, false);
    auto r = json_reply(200, body);
    r.set("ETag", etag);
    r.set("Cache-Control", "no-cache");
    return r;
}

namespace {
// "state=queued,running" and repeated state= both work.
std::optional<Response> read_states(const Target& t, catalog::JobFilter& f) {
    for (const auto& s : t.all("state")) {
        std::size_t start = 0;
        for (;;) {
            auto comma = s.find(',', start);
            std::string one = s.substr(start, comma == std::string::npos ? comma : comma - start);
            if (!catalog::is_state(one)) {
                return bad_param("state", one,
                                 "queued, running, succeeded, failed, cancelling, cancelled");
            }
            f.states.push_back(one);
            if (comma == std::string::npos) break;
            start = comma + 1;
        }
    }
    return std::nullopt;
}

// The listing's filters, sort and page size from the query; a refusal names the parameter.
std::optional<Response> read_job_filter(const Target& t, const Services& svc, const Caller& who,
                                        catalog::JobFilter& f, int& limit) {
    if (auto r = read_states(t, f)) return r;
    f.owner = t.get("owner");
    if (svc.config.visibility_own && !who.admin) {
        if (f.owner && *f.owner != who.name) {
            return problem(403, spec::codes::forbidden, "Forbidden",
                           "visibility is 'own': you may list only your own jobs");
        }
        f.owner = who.name;
    }
    f.series = t.get("series");
    f.condition = t.get("condition");
    f.campaign = t.get("campaign");
    f.label = t.get("label");
    if (auto v = t.get("n")) {
        auto n = to_int(*v);
        if (!n || *n < 0) return bad_param("n", *v, "non-negative integer");
        f.n = n;
    }
    if (auto v = t.get("phi")) {
        auto d = to_double(*v);
        if (!d) return bad_param("phi", *v, "a number");
        f.phi = d;
    }
    if (auto v = t.get("gamma_o")) {
        auto d = to_double(*v);
        if (!d) return bad_param("gamma_o", *v, "a number");
        f.gamma_o = d;
    }
    for (const char* k : {"created_after", "created_before"}) {
        if (auto v = t.get(k)) {
            auto ms = parse_rfc3339(*v);
            if (!ms) return bad_param(k, *v, "RFC 3339 time, e.g. 2026-12-12T05:00:00Z");
            (std::string(k) == "created_after" ? f.created_after : f.created_before) = ms;
        }
    }
    if (auto v = t.get("sort")) {
        if (*v == "created_at" || *v == "created_at:asc" || *v == "asc") {
            f.ascending = true;
        } else if (*v == "-created_at" || *v == "created_at:desc" || *v == "desc") {
            f.ascending = false;
        } else {
            return bad_param("sort", *v, "created_at:asc, created_at:desc (default)");
        }
    }
    if (auto v = t.get("limit")) {
        auto n = to_int(*v);
        if (!n || *n < 1 || *n > 1000) return bad_param("limit", *v, "integer in [1, 1000]");
        limit = static_cast<int>(*n);
    }
    return std::nullopt;
}

// Binds a cursor to the query it came from.
std::string filter_hash(const catalog::JobFilter& f) {
    json fj = {{"states", f.states},
               {"owner", f.owner.value_or("")},
               {"series", f.series.value_or("")},
               {"condition", f.condition.value_or("")},
               {"campaign", f.campaign.value_or("")},
               {"label", f.label.value_or("")},
               {"n", f.n ? *f.n : -1},
               {"phi", f.phi ? *f.phi : -1.0},
               {"gamma_o", f.gamma_o ? *f.gamma_o : -1.0},
               {"ca", f.created_after.value_or(-1)},
               {"cb", f.created_before.value_or(-1)},
               {"asc", f.ascending}};
    return sha256_hex(fj.dump()).substr(0, 16);
}

// The query of the next page for the Link header: this one's, with the new cursor.
std::string next_page_link(const Target& t, const std::string& next) {
    // Appended piece by piece: GCC 12 warns (-Wrestrict, a false positive) on "literal" +
    // std::string&& once this is inlined.
    std::string link = "</v1/jobs?";
    for (const auto& [k, v] : t.query) {
        if (k == "cursor") continue;
        link.append(percent_encode_component(k)).append("=");
        link.append(percent_encode_component(v)).append("&");
    }
    link.append("cursor=").append(percent_encode_component(next)).append(">; rel=\"next\"");
    return link;
}
}  // namespace

Response handle_list_jobs(const Request&, const Target& t, Services& svc, const Caller& who) {
    catalog::JobFilter f;
    int limit = 50;
    if (auto r = read_job_filter(t, svc, who, f, limit)) return *r;
    const std::string fhash = filter_hash(f);
    const std::string secret = svc.catalog.cursor_secret();
    if (auto c = t.get("cursor")) {
        auto pos = decode_cursor(*c, secret);
        if (!pos) {
            return problem(400, spec::codes::bad_query_parameter, "Invalid cursor",
                           "the cursor is malformed or was altered; restart from the first page");
        }
        if (pos->filter_hash != fhash || pos->ascending != f.ascending) {
            return problem(400, spec::codes::bad_query_parameter, "Cursor does not match the query",
                           "a cursor must be used with the same filters and sort it came from");
        }
        f.after = std::make_pair(pos->created_at, pos->id);
    }
    f.limit = limit + 1;
    auto rows = svc.catalog.list_jobs(f);
    bool more = static_cast<int>(rows.size()) > limit;
    if (more) rows.resize(static_cast<std::size_t>(limit));
    json items = json::array();
    for (const auto& j : rows) items.push_back(job_to_json(j));
    json body = {{"items", items}, {"count", items.size()}};
    Response r;
    if (more) {
        std::string next =
            encode_cursor({rows.back().created_at, rows.back().id, f.ascending, fhash}, secret);
        body["next_cursor"] = next;
        r.set("Link", next_page_link(t, next));
    } else {
        body["next_cursor"] = nullptr;
    }
    r.status = 200;
    r.body = body.dump();
    r.set("Content-Type", "application/json");
    return r;
}

Response handle_cancel(const std::string& id, Services& svc, const Caller& who) {
    auto job = svc.catalog.get_job(id);
    if (!job || !may_read(svc, who, job->owner)) {
        return problem(404, spec::codes::not_found, "Job not found", "no job with id '" + id + "'");
    }
    using C = catalog::CancelOutcome;
    C out = svc.catalog.request_cancel(id, who.name, who.admin);
    switch (out) {
        case C::not_found:
            return problem(404, spec::codes::not_found, "Job not found",
                           "no job with id '" + id + "'");
        case C::forbidden:
            return problem(403, spec::codes::forbidden, "Forbidden",
                           "job '" + id + "' belongs to '" + job->owner +
                               "'; only its owner or an admin may cancel it");
        case C::conflict:
            return problem(409, spec::codes::conflict, "Job already finished",
                           "job '" + id + "' is " + job->state + " and can no longer be cancelled",
                           {{"state", job->state}});
        case C::cancelling:
            svc.jobs.cancel(id);
            [[fallthrough]];
        case C::cancelled:
        case C::already: {
            auto now = svc.catalog.get_job(id);
            return json_reply(out == C::cancelling ? 202 : 200, job_to_json(*now));
        }
    }
    return problem(500, spec::codes::internal_error, "Internal error", "unexpected cancel outcome");
}

Response handle_pin(const std::string& id, bool pin, Services& svc, const Caller& who) {
    auto job = svc.catalog.get_job(id);
    if (!job || !may_read(svc, who, job->owner)) {
        return problem(404, spec::codes::not_found, "Job not found", "no job with id '" + id + "'");
    }
    using P = catalog::PinOutcome;
    switch (svc.catalog.set_pin(id, who.name, pin)) {
        case P::not_found:
            return problem(404, spec::codes::not_found, "Job not found",
                           "no job with id '" + id + "'");
        case P::forbidden:
            return problem(403, spec::codes::forbidden, "Forbidden",
                           "job '" + id + "' belongs to '" + job->owner +
                               "'; only its owner may pin or unpin it");
        case P::purged: {
            auto cur = svc.catalog.get_job(id);
            std::int64_t at = cur && cur->purged_at ? *cur->purged_at : now_ms();
            return problem(409, spec::codes::conflict, "Job already purged",
                           "the files of job '" + id +
                               "' were already deleted by the retention policy; there is "
                               "nothing left to pin",
                           {{"purged_at", rfc3339(at)}});
        }
        case P::changed:
        case P::unchanged: {
            auto now = svc.catalog.get_job(id);
            return json_reply(200, job_to_json(*now));
        }
    }
    return problem(500, spec::codes::internal_error, "Internal error", "unexpected pin outcome");
}

Response handle_events(const Request& req, const Target& t, const std::string& id, Services& svc,
                       const Caller& who) {
    auto job = svc.catalog.get_job(id);
    if (!job || !may_read(svc, who, job->owner)) {
        return problem(404, spec::codes::not_found, "Job not found", "no job with id '" + id + "'");
    }
    std::int64_t last = 0;
    std::string lei = req.header("Last-Event-ID");
    if (lei.empty()) lei = t.get("last_event_id").value_or("");
    if (!lei.empty()) {
        auto v = to_int(lei);
        if (!v || *v < 0) return bad_param("Last-Event-ID", lei, "non-negative integer");
        last = *v;
    }
    Response r;
    r.status = 200;
    r.set("Content-Type", "text/event-stream");
    r.set("Cache-Control", "no-cache");
    r.sse = SseStream{id, last};
    return r;
}

}  // namespace demlab::server::api
