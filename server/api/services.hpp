#pragma once
// Everything the router needs, passed explicitly so tests can assemble it from fakes.

#include <atomic>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>

#include "api/payload_access.hpp"
#include "catalog/catalog.hpp"
#include "jobs/spec_gateway.hpp"
#include "jobs/worker_pool.hpp"
#include "metrics/metrics.hpp"

namespace demlab::server::api {

struct ServiceConfig {
    std::filesystem::path data_dir;
    std::filesystem::path assembly_cache;
    bool visibility_own = false;  ///< false: users see all lab jobs; true: only their own
    int max_queued_per_user = 10000;
    int max_campaign_jobs = 5000;
    std::string code_version = "unknown";
    std::string runner_name = "none";
    int sse_poll_ms = 200;
    int sse_keepalive_ms = 15000;
};

struct Services {
    Services(catalog::Catalog& c, jobs::SpecGateway& s, jobs::JobControl& j, metrics::Registry& m,
             PayloadAccess* p, ServiceConfig cfg)
        : catalog(c), spec(s), jobs(j), metrics(m), payloads(p), config(std::move(cfg)) {}
    catalog::Catalog& catalog;
    jobs::SpecGateway& spec;
    jobs::JobControl& jobs;
    metrics::Registry& metrics;
    PayloadAccess* payloads = nullptr;
    ServiceConfig config;
    std::atomic<bool> draining{false};
    /// Payload SHA-256 verified against the catalog, keyed by "path|size|mtime".
    std::mutex verified_mu;
    std::map<std::string, std::string> verified;
};

}  // namespace demlab::server::api
