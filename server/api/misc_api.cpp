// Campaigns, assemblies, health, metrics, OpenAPI.
#include <fstream>

#include "api/problem.hpp"
#include "api/router.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

using nlohmann::json;

Response handle_campaign(const std::string& id, Services& svc, const Caller& who) {
    auto c = svc.catalog.get_campaign(id);
    if (!c || !may_read(svc, who, c->owner)) {
        return problem(404, spec::codes::not_found, "Campaign not found",
                       "no campaign with id '" + id + "'");
    }
    json states = json::object();
    std::int64_t done = 0;
    for (const auto& [st, n] : svc.catalog.campaign_state_counts(id)) {
        states[st] = n;
        if (catalog::is_terminal(st)) done += n;
    }
    return json_reply(
        200, {{"id", c->id},
              {"owner", c->owner},
              {"name", c->name.value_or("")},
              {"job_count", c->job_count},
              {"states", states},
              {"done", done == c->job_count},
              {"created_at", rfc3339(c->created_at)},
              {"campaign", c->body.contains("campaign") ? c->body["campaign"] : c->body},
              {"links", {{"self", "/v1/campaigns/" + id}, {"jobs", "/v1/jobs?campaign=" + id}}}});
}

Response handle_assemblies(Services& svc) {
    json items = json::array();
    const auto& dir = svc.config.assembly_cache;
    std::error_code ec;
    if (!dir.empty() && std::filesystem::is_directory(dir, ec)) {
        std::vector<std::filesystem::path> files;
        for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
            if (e.path().extension() == ".json") files.push_back(e.path());
        }
        std::sort(files.begin(), files.end());
        for (const auto& p : files) {
            std::ifstream in(p);
            auto meta = json::parse(in, nullptr, false);
            if (meta.is_discarded()) continue;
            auto h5 = p;
            h5.replace_extension(".h5");
            json item = {{"hash", p.stem().string()}, {"metadata", meta}};
            auto sz = std::filesystem::file_size(h5, ec);
            item["size_bytes"] = ec ? json(nullptr) : json(sz);
            items.push_back(item);
        }
    }
    return json_reply(200, {{"items", items}, {"count", items.size()}});
}

Response handle_health(Services& svc) {
    return json_reply(200, {{"status", svc.draining ? "draining" : "ok"},
                            {"code_version", svc.config.code_version},
                            {"runner", svc.config.runner_name},
                            {"spec_validation", "demlab::spec"},
                            {"workers", svc.jobs.worker_count()},
                            {"busy_workers", svc.jobs.busy_workers()},
                            {"payload_reader", svc.payloads != nullptr},
                            {"time", rfc3339(now_ms())}});
}

Response handle_metrics(Services& svc) {
    metrics::Registry::Snapshot s;
    s.jobs_by_state = svc.catalog.state_counts();
    s.workers = svc.jobs.worker_count();
    s.running_workers = svc.jobs.busy_workers();
    Response r;
    r.status = 200;
    r.body = svc.metrics.render(s);
    r.set("Content-Type", "text/plain; version=0.0.4; charset=utf-8");
    return r;
}

Response handle_openapi() {
    Response r;
    r.status = 200;
    r.body = openapi_json();
    r.set("Content-Type", "application/json");
    return r;
}

}  // namespace demlab::server::api
