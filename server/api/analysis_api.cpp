// GET /v1/campaigns/{id}/analysis: the paper's campaign analyses over the payloads of a
// campaign's succeeded jobs, computed on request (the ETag names the set of payloads and the
// counts of the other jobs, so a client that polls a finished campaign gets 304 without a
// recomputation).
#include "api/problem.hpp"
#include "api/router.hpp"
#include "common/sha256.hpp"
#include "reproduce/campaign_analysis.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

using nlohmann::json;

CampaignAnalyser make_campaign_analyser() {
    return [](const std::vector<AnalysisInput>& inputs) {
        std::vector<reproduce::NamedPayload> named;
        for (const auto& in : inputs) named.push_back({in.job_id, in.file});
        return reproduce::analyse_payloads(named);
    };
}

Response handle_campaign_analysis(const Request& req, const std::string& id, Services& svc,
                                  const Caller& who) {
    const auto c = svc.catalog.get_campaign(id);
    if (!c || !may_read(svc, who, c->owner))
        return problem(404, spec::codes::not_found, "Campaign not found",
                       "no campaign with id '" + id + "'");
    if (!svc.analyse)  // a Services made without one (the router's unit tests)
        return problem(501, spec::codes::not_in_build, "Campaign analysis unavailable",
                       "this demlabd serves no campaign analysis; fetch the payloads and run "
                       "`demlab analyze campaign`");
    std::vector<AnalysisInput> inputs;
    json purged = json::array();
    std::int64_t pending = 0, failed = 0, total = 0;
    std::string fingerprint = svc.config.code_version;
    catalog::JobFilter f;
    f.campaign = id;
    f.ascending = true;
    f.limit = 1000;
    for (;;) {  // every page, oldest first: the inputs' order is the campaign's
        const auto page = svc.catalog.list_jobs(f);
        for (const auto& j : page) {
            ++total;
            if (!catalog::is_terminal(j.state)) {
                ++pending;
                continue;
            }
            if (j.state != "succeeded") {
                ++failed;
                continue;
            }
            if (j.purged_at) {
                purged.push_back(j.id);
                continue;
            }
            const auto res = svc.catalog.get_result(j.id);
            if (!res) continue;
            inputs.push_back({j.id, svc.config.data_dir / res->payload_path});
            fingerprint += "|" + j.id + ":" + res->payload_sha256;
        }
        if (static_cast<int>(page.size()) < f.limit) break;
        f.after = std::pair{page.back().created_at, page.back().id};
    }
    // The document also counts the jobs without a payload: a pending job that ends cancelled
    // changes `complete` with the payloads unchanged.
    fingerprint += "|pending:" + std::to_string(pending) + "|failed:" + std::to_string(failed) +
                   "|purged:" + purged.dump();
    const std::string etag = "\"a" + sha256_hex(fingerprint).substr(0, 32) + "\"";
    if (req.if_none_match(etag)) return not_modified(etag);
    json body = svc.analyse(inputs);
    body["campaign"] = id;
    body["jobs"] = {{"total", total},
                    {"analysed_payloads", inputs.size()},
                    {"pending", pending},
                    {"failed_or_cancelled", failed},
                    {"purged", purged}};
    body["complete"] = pending == 0;
    body["links"] = {{"campaign", "/v1/campaigns/" + id}, {"jobs", "/v1/jobs?campaign=" + id}};
    Response r = json_reply(200, body);
    r.set("ETag", etag);
    r.set("Cache-Control", "no-cache");
    return r;
}

}  // namespace demlab::server::api
