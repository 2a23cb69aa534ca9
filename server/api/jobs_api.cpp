// Endpoints of the jobs resource: submit, list, get, cancel, events.
#include <charconv>
#include <cmath>

#include "api/cursor.hpp"
#include "api/job_json.hpp"
#include "api/problem.hpp"
#include "api/router.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "jobs/index_fields.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

using nlohmann::json;

namespace {
// Deepest nesting a request body may have: an experiment is ~4 levels deep, a campaign ~6.
constexpr int kMaxBodyDepth = 64;
// JSON values (objects, arrays, scalars) one request body may hold. An experiment has ~100 and a
// campaign's sweep lists a few thousand; an imported packing is one string. Each parsed value
// costs nlohmann ~50-250 bytes, so a 30 MiB body of [[],[],...] (10 million values) took the
// daemon from 41 MB to 2.7 GB before this budget.
constexpr std::size_t kMaxBodyValues = 100000;

// The daemon's limits, judged from the spec before the 202: a job the server would refuse to
// finish is refused before it queues (and before minutes of packing or gigabytes of disk).
std::optional<json> over_limits(const job::SpecCheck& c, const ServiceConfig& cfg) {
    if (cfg.max_particles > 0 && c.particles > cfg.max_particles) {
        const bool imported = c.canonical->at("assembly").contains("import");
        return problem_object(
            422, spec::codes::too_many_particles, "Too many particles",
            "the assembly has " + std::to_string(c.particles) +
                " particles; this server allows at most " + std::to_string(cfg.max_particles) +
                " (--max-particles)",
            {{"pointer", imported ? "/assembly/import/content" : "/assembly/generate/particles"},
             {"limit", cfg.max_particles}});
    }
    if (cfg.max_payload_bytes > 0 && c.payload_bytes > cfg.max_payload_bytes) {
        return problem_object(
            422, spec::codes::payload_too_large, "Payload too large",
            "the outputs asked for make a payload of about " + std::to_string(c.payload_bytes) +
                " bytes; this server stores at most " + std::to_string(cfg.max_payload_bytes) +
                " per job (--max-payload-bytes): record less often (profile_interval, "
                "timeseries_interval), fewer slices or snapshots",
            {{"pointer", "/outputs"},
             {"estimate", c.payload_bytes},
             {"limit", cfg.max_payload_bytes}});
    }
    return std::nullopt;
}

Response bad_param(const std::string& name, const std::string& value, const std::string& allowed) {
    return problem(400, spec::codes::bad_query_parameter, "Invalid query parameter",
                   "parameter '" + name + "' = '" + value + "' is invalid; allowed: " + allowed,
                   {{"parameter", name}, {"value", value}, {"allowed", allowed}});
}

std::optional<std::int64_t> to_int(const std::string& s) {
    std::int64_t v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
    return v;
}

std::optional<double> to_double(const std::string& s) {
    if (s.empty()) return std::nullopt;
    try {
        std::size_t pos = 0;
        double v = std::stod(s, &pos);
        if (pos != s.size() || !std::isfinite(v)) return std::nullopt;
        return v;
    } catch (...) {
        return std::nullopt;
    }
}

json job_link(const std::string& id) {
    return {{"self", "/v1/jobs/" + id},
            {"events", "/v1/jobs/" + id + "/events"},
            {"result", "/v1/results/" + id}};
}

bool valid_idempotency_key(const std::string& k) {
    if (k.empty() || k.size() > 200) return false;
    for (char c : k) {
        if (c < 0x21 || c > 0x7e) return false;
    }
    return true;
}

}  // namespace

Response handle_submit(const Request& req, const Target& t, Services& svc, const Caller& who) {
    if (svc.draining) {
        auto r = problem(503, spec::codes::unavailable, "Shutting down",
                         "the daemon is draining for shutdown and accepts no submissions; retry "
                         "after it restarts");
        r.set("Retry-After", "5");
        return r;
    }
    std::string ctype = req.header("Content-Type");
    if (!ctype.empty() && ctype.find("application/json") == std::string::npos &&
        ctype.find("+json") == std::string::npos) {
        return problem(415, spec::codes::unsupported_media_type, "Unsupported media type",
                       "POST /v1/jobs takes application/json, not '" + ctype + "'");
    }
    json body;
    // Refused while parsing, before anything else touches the value: nesting deeper than any
    // experiment needs (60,000 levels made dump() recurse until the daemon crashed), and numbers
    // a double cannot hold (1e400 became inf and reached the catch-all 500).
    struct Refused {
        std::string why;
        int status = 400;
    };
    try {
        std::size_t values = 0;
        const json::parser_callback_t guard = [&values](int depth, json::parse_event_t event,
                                                        json& parsed) {
            if (depth > kMaxBodyDepth)
                throw Refused{"the request body nests deeper than " +
                              std::to_string(kMaxBodyDepth) + " levels"};
            if ((event == json::parse_event_t::value ||
                 event == json::parse_event_t::object_start ||
                 event == json::parse_event_t::array_start) &&
                ++values > kMaxBodyValues)
                throw Refused{"the request body holds more than " + std::to_string(kMaxBodyValues) +
                                  " JSON values",
                              413};
            if (event == json::parse_event_t::value && parsed.is_number_float() &&
                !std::isfinite(parsed.get<double>()))
                throw Refused{
                    "the request body holds a number outside the range of a double "
                    "(about ±1.8e308)"};
            return true;
        };
        body = json::parse(req.body, guard);
    } catch (const json::parse_error& e) {
        return problem(
            400, spec::codes::malformed_json, "Malformed JSON",
            "the request body is not valid JSON (error at byte " + std::to_string(e.byte) + ")",
            {{"byte", e.byte}});
    } catch (const json::out_of_range&) {  // the parser's own "number overflow" (406)
        return problem(400, spec::codes::malformed_json, "Malformed JSON",
                       "the request body holds a number outside the range of a double (about "
                       "±1.8e308)");
    } catch (const Refused& r) {
        if (r.status == 413)
            return problem(413, spec::codes::body_too_large, "Request body too large", r.why,
                           {{"limit_values", kMaxBodyValues}});
        return problem(400, spec::codes::malformed_json, "Malformed JSON", r.why);
    }
    if (!body.is_object()) {
        return problem(422, spec::codes::wrong_type, "Invalid experiment",
                       "the request body must be a JSON object (an experiment or a campaign)",
                       {{"pointer", ""}});
    }
    bool force = false;
    if (auto f = t.get("force")) {
        if (*f == "true" || *f == "1") {
            force = true;
        } else if (*f != "false" && *f != "0") {
            return bad_param("force", *f, "true, false");
        }
    }
    int priority = 0;
    if (auto p = t.get("priority")) {
        auto v = to_int(*p);
        if (!v || *v < -10 || *v > 10) return bad_param("priority", *p, "integer in [-10, 10]");
        priority = static_cast<int>(*v);
    }
    std::optional<std::string> idem;
    if (std::string k = req.header("Idempotency-Key"); !k.empty()) {
        if (!valid_idempotency_key(k)) {
            return problem(400, spec::codes::bad_query_parameter, "Invalid Idempotency-Key",
                           "Idempotency-Key must be 1-200 printable ASCII characters");
        }
        idem = k;
    }

    catalog::SubmitRequest sub;
    sub.owner = who.name;
    sub.force = force;
    sub.dedupe_any_owner = !svc.config.visibility_own;
    sub.max_queued_per_user = svc.config.max_queued_per_user;
    sub.idempotency_key = idem;
    sub.body_sha256 = sha256_hex(body.dump());

    std::vector<json> raws;
    bool is_campaign = body.contains("campaign");
    if (is_campaign) {
        json problems = json::array();
        raws = svc.spec.expand_campaign(body, problems);
        if (!problems.empty()) return validation_problem(problems);
        if (raws.empty()) {
            return problem(422, spec::codes::item_count, "Empty campaign",
                           "the campaign expands to no experiments", {{"pointer", "/campaign"}});
        }
        if (static_cast<int>(raws.size()) > svc.config.max_campaign_jobs) {
            return problem(422, spec::codes::campaign_too_large, "Campaign too large",
                           "the campaign expands to " + std::to_string(raws.size()) +
                               " experiments; the limit is " +
                               std::to_string(svc.config.max_campaign_jobs),
                           {{"pointer", "/campaign"}});
        }
        const json& c = body["campaign"];
        sub.campaign_name = c.is_object() && c.contains("name") && c["name"].is_string()
                                ? c["name"].get<std::string>()
                                : std::string();
        sub.campaign_body = body;
    } else {
        raws.push_back(body);
    }
    std::int64_t adding = 0;  // payload bytes these jobs will store (their estimates)
    for (std::size_t i = 0; i < raws.size(); ++i) {
        auto check = svc.spec.load_experiment(raws[i]);
        if (!check.canonical) {
            if (is_campaign) {
                for (auto& p : check.problems) p["experiment_index"] = i;
            }
            return validation_problem(check.problems);
        }
        adding += std::max<std::int64_t>(0, check.payload_bytes);
        if (auto refused = over_limits(check, svc.config)) {
            if (is_campaign) (*refused)["experiment_index"] = i;
            return validation_problem(json::array({std::move(*refused)}));
        }
        catalog::NewJob nj;
        nj.index = jobs::index_fields(*check.canonical);
        nj.canonical_spec = std::move(*check.canonical);
        nj.spec_hash = check.hash;
        nj.priority = priority;
        sub.jobs.push_back(std::move(nj));
    }
    if (svc.config.max_stored_bytes_per_user > 0) {
        // The quota counts what is stored and what these jobs will store (their estimates).
        const std::int64_t stored = svc.catalog.stored_bytes(who.name);
        if (stored + adding > svc.config.max_stored_bytes_per_user) {
            auto r = problem(429, spec::codes::quota_exceeded, "Stored-bytes quota exceeded",
                             "user '" + who.name + "' stores " + std::to_string(stored) +
                                 " payload bytes and this request adds about " +
                                 std::to_string(adding) + "; the quota is " +
                                 std::to_string(svc.config.max_stored_bytes_per_user) +
                                 " (--max-stored-bytes-per-user): unpin or let retention remove "
                                 "old results",
                             {{"stored", stored},
                              {"adding", adding},
                              {"limit", svc.config.max_stored_bytes_per_user}});
            return r;
        }
    }
    sub.make_response = [&](const std::vector<std::string>& ids,
                            const std::optional<std::string>& campaign_id,
                            const std::optional<std::string>& existing) {
        catalog::StoredResponse r;
        if (existing) {
            r.status = 200;
            r.location = "/v1/jobs/" + *existing;
            r.body = json{{"id", *existing},
                          {"state", "succeeded"},
                          {"existing", true},
                          {"detail",
                           "an identical experiment (same spec hash) already succeeded; "
                           "submit with ?force=true to run it again"},
                          {"links", job_link(*existing)}}
                         .dump();
        } else if (campaign_id) {
            r.status = 202;
            r.location = "/v1/campaigns/" + *campaign_id;
            r.body = json{{"id", *campaign_id},
                          {"job_ids", ids},
                          {"state", "queued"},
                          {"links",
                           {{"self", r.location}, {"jobs", "/v1/jobs?campaign=" + *campaign_id}}}}
                         .dump();
        } else {
            r.status = 202;
            r.location = "/v1/jobs/" + ids.at(0);
            r.body =
                json{{"id", ids.at(0)}, {"state", "queued"}, {"links", job_link(ids.at(0))}}.dump();
        }
        return r;
    };
    auto out = svc.catalog.submit(sub);
    using K = catalog::SubmitOutcome::Kind;
    switch (out.kind) {
        case K::idempotency_conflict:
            return problem(422, spec::codes::idempotency_key_reused, "Idempotency-Key reused",
                           "this Idempotency-Key was already used with a different request body");
        case K::queue_full: {
            auto r = problem(429, spec::codes::quota_exceeded, "Too many queued jobs",
                             "user '" + who.name + "' has " + std::to_string(out.queued_now) +
                                 " queued jobs; the limit is " +
                                 std::to_string(svc.config.max_queued_per_user),
                             {{"limit", svc.config.max_queued_per_user}});
            r.set("Retry-After", "30");
            return r;
        }
        case K::created:
            svc.metrics.count_submitted(out.job_ids.size());
            svc.jobs.notify_new_work();
            [[fallthrough]];
        case K::existing:
        case K::replayed: {
            Response r;
            r.status = out.response.status;
            r.body = out.response.body;
            r.set("Content-Type", "application/json");
            r.set(r.status == 202 ? "Location" : "Content-Location", out.response.location);
            if (out.kind == K::replayed) r.set("Idempotent-Replayed", "true");
            return r;
        }
    }
    return problem(500, spec::codes::internal_error, "Internal error", "unexpected submit outcome");
}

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

Response handle_list_jobs(const Request&, const Target& t, Services& svc, const Caller& who) {
    catalog::JobFilter f;
    for (const auto& s : t.all("state")) {
        std::size_t start = 0;
        for (;;) {  // "state=queued,running" and repeated state= both work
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
    int limit = 50;
    if (auto v = t.get("limit")) {
        auto n = to_int(*v);
        if (!n || *n < 1 || *n > 1000) return bad_param("limit", *v, "integer in [1, 1000]");
        limit = static_cast<int>(*n);
    }
    // The filter hash binds a cursor to the query it came from.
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
    std::string fhash = sha256_hex(fj.dump()).substr(0, 16);
    std::string secret = svc.catalog.cursor_secret();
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
        // Rebuild the query for the Link header with the new cursor.
        std::string q;
        for (const auto& [k, v] : t.query) {
            if (k == "cursor") continue;
            q += (q.empty() ? "" : "&") + percent_encode_component(k) + "=" +
                 percent_encode_component(v);
        }
        q += (q.empty() ? "" : "&") + std::string("cursor=") + percent_encode_component(next);
        r.set("Link", "</v1/jobs?" + q + ">; rel=\"next\"");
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
