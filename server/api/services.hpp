#pragma once
// Everything the router needs, passed explicitly so tests can assemble it from fakes.

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "api/payload_access.hpp"
#include "catalog/catalog.hpp"
#include "job/spec_gateway.hpp"
#include "jobs/worker_pool.hpp"
#include "metrics/metrics.hpp"

namespace demlab::server::api {

struct ServiceConfig {
    std::filesystem::path data_dir;
    std::filesystem::path assembly_cache;
    bool visibility_own = false;  ///< false: users see all lab jobs; true: only their own
    int max_queued_per_user = 10000;
    int max_campaign_jobs = 5000;
    /// Refused at submission (422) from the spec's estimate (spec::estimate_job); 0: no limit.
    std::int64_t max_particles = 200000;
    std::int64_t max_payload_bytes = std::int64_t(2) << 30;
    /// Payload bytes one user may keep stored, counting the estimates of what they submit
    /// (429 demlab.limits.005 beyond); 0: no quota.
    std::int64_t max_stored_bytes_per_user = 0;
    std::string code_version = "unknown";
    std::string runner_name = "none";
    int sse_poll_ms = 200;
    int sse_keepalive_ms = 15000;
};

/// One payload for a campaign analysis: the job id it came from and its file.
struct AnalysisInput {
    std::string job_id;
    std::filesystem::path file;
};
/// The paper's analyses over payloads (reproduce::analyse_payloads); a Services made without
/// one (the router's unit tests) answers 501 on the analysis endpoint.
using CampaignAnalyser = std::function<nlohmann::json(const std::vector<AnalysisInput>&)>;
CampaignAnalyser make_campaign_analyser();

struct Services {
    Services(catalog::Catalog& c, job::SpecGateway& s, jobs::JobControl& j, metrics::Registry& m,
             PayloadAccess* p, ServiceConfig cfg)
        : catalog(c), spec(s), jobs(j), metrics(m), payloads(p), config(std::move(cfg)) {}
    catalog::Catalog& catalog;
    job::SpecGateway& spec;
    jobs::JobControl& jobs;
    metrics::Registry& metrics;
    PayloadAccess* payloads = nullptr;  ///< the daemon always sets it (data endpoints)
    CampaignAnalyser analyse;           ///< set by the daemon (make_campaign_analyser)
    ServiceConfig config;
    std::atomic<bool> draining{false};
    /// Payload SHA-256 verified against the catalog, keyed by "path|size|mtime".
    std::mutex verified_mu;
    std::map<std::string, std::string> verified;
};

}  // namespace demlab::server::api
