#include "api/job_json.hpp"

#include "common/util.hpp"

namespace demlab::server::api {

nlohmann::json job_to_json(const catalog::JobRow& j) {
    using nlohmann::json;
    json o = {{"id", j.id},
              {"owner", j.owner},
              {"state", j.state},
              {"priority", j.priority},
              {"spec_hash", j.spec_hash},
              {"progress", j.progress},
              {"attempts", j.attempts},
              {"created_at", rfc3339(j.created_at)},
              {"updated_at", rfc3339(j.updated_at)},
              {"revision", j.revision}};
    o["campaign_id"] = j.campaign_id ? json(*j.campaign_id) : json(nullptr);
    o["campaign_name"] = j.campaign_name ? json(*j.campaign_name) : json(nullptr);
    o["started_at"] = j.started_at ? json(rfc3339(*j.started_at)) : json(nullptr);
    o["finished_at"] = j.finished_at ? json(rfc3339(*j.finished_at)) : json(nullptr);
    o["strain"] = j.strain ? json(*j.strain) : json(nullptr);
    o["eta_s"] = j.eta_s ? json(*j.eta_s) : json(nullptr);
    o["step"] = j.step ? json(*j.step) : json(nullptr);
    o["planned_steps"] = j.planned_steps ? json(*j.planned_steps) : json(nullptr);
    o["stage"] = j.stage ? json(*j.stage) : json(nullptr);
    o["cancel_requested"] = j.cancel_requested;
    json idx = json::object();
    if (j.index.series) idx["series"] = *j.index.series;
    if (j.index.n) idx["n"] = *j.index.n;
    if (j.index.phi) idx["phi"] = *j.index.phi;
    if (j.index.gamma_o) idx["gamma_o"] = *j.index.gamma_o;
    if (j.index.condition) idx["condition"] = *j.index.condition;
    if (j.index.seed) idx["seed"] = *j.index.seed;
    if (j.index.label) idx["label"] = *j.index.label;
    o["index"] = idx;
    if (j.error_code && j.state != "succeeded") {
        o["error"] = {{"code", *j.error_code},
                      {"kind", j.error_kind.value_or("system")},
                      {"message", j.error_message.value_or("")}};
    } else {
        o["error"] = nullptr;
    }
    if (j.integrity_flag) o["integrity_flag"] = true;
    o["pinned"] = j.pinned_at.has_value();
    if (j.pinned_at) {
        o["pinned_by"] = j.pinned_by.value_or("");
        o["pinned_at"] = rfc3339(*j.pinned_at);
    }
    o["purged_at"] = j.purged_at ? json(rfc3339(*j.purged_at)) : json(nullptr);
    o["links"] = {{"self", "/v1/jobs/" + j.id},
                  {"events", "/v1/jobs/" + j.id + "/events"},
                  {"result", "/v1/results/" + j.id}};
    return o;
}

}  // namespace demlab::server::api
