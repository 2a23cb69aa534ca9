// POST /v1/jobs: an experiment or a campaign, from the request's bytes to the 202. Each step
// refuses with its own problem before the next touches the request; only the last writes.
#include <cmath>

#include "api/job_json.hpp"
#include "api/problem.hpp"
#include "api/query_params.hpp"
#include "api/router.hpp"
#include "common/sha256.hpp"
#include "jobs/index_fields.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

using nlohmann::json;

namespace {
using Refusal = std::optional<Response>;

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

Refusal refuse_while_draining(const Services& svc) {
    if (!svc.draining) return std::nullopt;
    auto r = problem(503, spec::codes::unavailable, "Shutting down",
                     "the daemon is draining for shutdown and accepts no submissions; retry "
                     "after it restarts");
    r.set("Retry-After", "5");
    return r;
}

Refusal refuse_media_type(const Request& req) {
    std::string ctype = req.header("Content-Type");
    if (ctype.empty() || ctype.find("application/json") != std::string::npos ||
        ctype.find("+json") != std::string::npos)
        return std::nullopt;
    return problem(415, spec::codes::unsupported_media_type, "Unsupported media type",
                   "POST /v1/jobs takes application/json, not '" + ctype + "'");
}

// Refused while parsing, before anything else touches the value: nesting deeper than any
// experiment needs (60,000 levels made dump() recurse until the daemon crashed), and numbers a
// double cannot hold (1e400 became inf and reached the catch-all 500).
Refusal parse_body(const std::string& text, json& body) {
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
        body = json::parse(text, guard);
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
    return std::nullopt;
}

// ?force, ?priority and the Idempotency-Key header.
Refusal read_options(const Request& req, const Target& t, catalog::SubmitRequest& sub,
                     int& priority) {
    if (auto f = t.get("force")) {
        if (*f == "true" || *f == "1") {
            sub.force = true;
        } else if (*f != "false" && *f != "0") {
            return bad_param("force", *f, "true, false");
        }
    }
    if (auto p = t.get("priority")) {
        auto v = to_int(*p);
        if (!v || *v < -10 || *v > 10) return bad_param("priority", *p, "integer in [-10, 10]");
        priority = static_cast<int>(*v);
    }
    if (std::string k = req.header("Idempotency-Key"); !k.empty()) {
        if (!valid_idempotency_key(k)) {
            return problem(400, spec::codes::bad_query_parameter, "Invalid Idempotency-Key",
                           "Idempotency-Key must be 1-200 printable ASCII characters");
        }
        sub.idempotency_key = k;
    }
    return std::nullopt;
}

// The experiments of the body: itself, or its campaign's expansion.
Refusal expand(const json& body, Services& svc, catalog::SubmitRequest& sub,
               std::vector<json>& raws) {
    if (!body.contains("campaign")) {
        raws.push_back(body);
        return std::nullopt;
    }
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
    return std::nullopt;
}

// Each experiment validated and canonicalised, within the server's limits; `adding` sums the
// payload bytes they will store (their estimates).
Refusal admit(const std::vector<json>& raws, bool is_campaign, int priority, Services& svc,
              catalog::SubmitRequest& sub, std::int64_t& adding) {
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
    return std::nullopt;
}

// The quota counts what is stored and what these jobs will store (their estimates).
Refusal refuse_over_quota(Services& svc, const Caller& who, std::int64_t adding) {
    if (svc.config.max_stored_bytes_per_user <= 0) return std::nullopt;
    const std::int64_t stored = svc.catalog.stored_bytes(who.name);
    if (stored + adding <= svc.config.max_stored_bytes_per_user) return std::nullopt;
    return problem(
        429, spec::codes::quota_exceeded, "Stored-bytes quota exceeded",
        "user '" + who.name + "' stores " + std::to_string(stored) +
            " payload bytes and this request adds about " + std::to_string(adding) +
            "; the quota is " + std::to_string(svc.config.max_stored_bytes_per_user) +
            " (--max-stored-bytes-per-user): unpin or let retention remove old "
            "results",
        {{"stored", stored}, {"adding", adding}, {"limit", svc.config.max_stored_bytes_per_user}});
}

// The answer the catalog stores with the submission (an idempotent retry gets it again).
catalog::StoredResponse submit_response(const std::vector<std::string>& ids,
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
        r.body =
            json{{"id", *campaign_id},
                 {"job_ids", ids},
                 {"state", "queued"},
                 {"links", {{"self", r.location}, {"jobs", "/v1/jobs?campaign=" + *campaign_id}}}}
                .dump();
    } else {
        r.status = 202;
        r.location = "/v1/jobs/" + ids.at(0);
        r.body =
            json{{"id", ids.at(0)}, {"state", "queued"}, {"links", job_link(ids.at(0))}}.dump();
    }
    return r;
}

Response respond(const catalog::SubmitOutcome& out, Services& svc, const Caller& who) {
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
}  // namespace

Response handle_submit(const Request& req, const Target& t, Services& svc, const Caller& who) {
    if (auto r = refuse_while_draining(svc)) return *r;
    if (auto r = refuse_media_type(req)) return *r;
    json body;
    if (auto r = parse_body(req.body, body)) return *r;

    catalog::SubmitRequest sub;
    sub.owner = who.name;
    sub.dedupe_any_owner = !svc.config.visibility_own;
    sub.max_queued_per_user = svc.config.max_queued_per_user;
    int priority = 0;
    if (auto r = read_options(req, t, sub, priority)) return *r;
    sub.body_sha256 = sha256_hex(body.dump());

    std::vector<json> raws;
    if (auto r = expand(body, svc, sub, raws)) return *r;
    std::int64_t adding = 0;
    if (auto r = admit(raws, body.contains("campaign"), priority, svc, sub, adding)) return *r;
    if (auto r = refuse_over_quota(svc, who, adding)) return *r;
    sub.make_response = submit_response;
    return respond(svc.catalog.submit(sub), svc, who);
}

}  // namespace demlab::server::api
