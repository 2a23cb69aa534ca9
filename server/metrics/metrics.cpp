#include "metrics/metrics.hpp"

#include <cstdio>

namespace demlab::server::metrics {

namespace {
std::string num(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.9g", v);
    return buf;
}
const std::vector<double> k_request_bounds = {0.0005, 0.001, 0.002, 0.005, 0.01, 0.025,
                                              0.05,   0.1,   0.25,  0.5,   1,    2.5};
// Fine below a millisecond: a local disk's fsync is a few tenths of one.
const std::vector<double> k_commit_bounds = {0.0001, 0.0002, 0.0003, 0.0005, 0.00075, 0.001,
                                             0.0015, 0.002,  0.003,  0.005,  0.01,    0.025,
                                             0.05,   0.1,    0.25,   1};
const std::vector<double> k_job_bounds = {0.1, 0.5, 1, 5, 10, 30, 60, 300, 900, 3600, 14400, 86400};
}  // namespace

std::string label_escape(const std::string& v) {
    std::string out;
    for (char c : v) {
        if (c == '\\' || c == '"') {
            out += '\\';
            out += c;
        } else if (c == '\n') {
            out += "\\n";
        } else {
            out += c;
        }
    }
    return out;
}

Histogram::Histogram(std::vector<double> bounds)
    : bounds_(std::move(bounds)), counts_(bounds_.size() + 1, 0) {}

void Histogram::observe(double v) {
    std::lock_guard lk(mu_);
    std::size_t i = 0;
    while (i < bounds_.size() && v > bounds_[i]) ++i;
    ++counts_[i];
    sum_ += v;
    ++count_;
}

void Histogram::render(std::string& out, const std::string& name, const std::string& labels) const {
    std::lock_guard lk(mu_);
    std::string sep = labels.empty() ? "" : ",";
    std::uint64_t cum = 0;
    for (std::size_t i = 0; i < bounds_.size(); ++i) {
        cum += counts_[i];
        out += name + "_bucket{" + labels + sep + "le=\"" + num(bounds_[i]) + "\"} " +
               std::to_string(cum) + "\n";
    }
    cum += counts_.back();
    out += name + "_bucket{" + labels + sep + "le=\"+Inf\"} " + std::to_string(cum) + "\n";
    std::string l = labels.empty() ? "" : "{" + labels + "}";
    out += name + "_sum" + l + " " + num(sum_) + "\n";
    out += name + "_count" + l + " " + std::to_string(count_) + "\n";
}

Registry::Registry()
    : work_(k_commit_bounds), commit_(k_commit_bounds), commit_wait_(k_commit_bounds) {}

void Registry::observe_commit(double work_s, double commit_s, const std::vector<double>& waits_s) {
    work_.observe(work_s);
    commit_.observe(commit_s);
    for (double w : waits_s) commit_wait_.observe(w);
}

void Registry::observe_request(const std::string& route, const std::string& method, int status,
                               double seconds) {
    std::lock_guard lk(mu_);
    request_latency_.try_emplace(route, k_request_bounds).first->second.observe(seconds);
    ++requests_[route + "|" + method + "|" + std::to_string(status)];
}

void Registry::observe_job(const std::string& final_state, double seconds) {
    std::lock_guard lk(mu_);
    job_duration_.try_emplace(final_state, k_job_bounds).first->second.observe(seconds);
    ++finished_[final_state];
}

std::string Registry::render(const Snapshot& s) const {
    std::string out;
    std::int64_t queued = 0;
    for (const auto& [st, n] : s.jobs_by_state) {
        if (st == "queued") queued = n;
    }
    out += "# HELP demlab_queue_depth Jobs waiting for a worker.\n";
    out += "# TYPE demlab_queue_depth gauge\n";
    out += "demlab_queue_depth " + std::to_string(queued) + "\n";
    out += "# HELP demlab_jobs Jobs in the catalog by state.\n# TYPE demlab_jobs gauge\n";
    for (const char* st : {"queued", "running", "succeeded", "failed", "cancelling", "cancelled"}) {
        std::int64_t n = 0;
        for (const auto& [k, v] : s.jobs_by_state) {
            if (k == st) n = v;
        }
        out += std::string("demlab_jobs{state=\"") + st + "\"} " + std::to_string(n) + "\n";
    }
    out += "# HELP demlab_workers Worker threads by activity.\n# TYPE demlab_workers gauge\n";
    out += "demlab_workers{state=\"busy\"} " + std::to_string(s.running_workers) + "\n";
    out += "demlab_workers{state=\"idle\"} " + std::to_string(s.workers - s.running_workers) + "\n";
    out += "# HELP demlab_jobs_submitted_total Jobs accepted since start.\n";
    out += "# TYPE demlab_jobs_submitted_total counter\n";
    out += "demlab_jobs_submitted_total " + std::to_string(submitted_.load()) + "\n";
    out += "# HELP demlab_particle_steps_per_second Particle-steps per second over running jobs.\n";
    out += "# TYPE demlab_particle_steps_per_second gauge\n";
    out += "demlab_particle_steps_per_second " + num(pss_.load()) + "\n";
    out += "# HELP demlab_retention_purged_jobs_total Jobs whose files retention deleted.\n";
    out += "# TYPE demlab_retention_purged_jobs_total counter\n";
    out += "demlab_retention_purged_jobs_total " + std::to_string(purged_jobs_.load()) + "\n";
    out += "# HELP demlab_retention_purged_bytes_total Bytes retention deleted.\n";
    out += "# TYPE demlab_retention_purged_bytes_total counter\n";
    out += "demlab_retention_purged_bytes_total " + std::to_string(purged_bytes_.load()) + "\n";
    out +=
        "# HELP demlab_retention_last_sweep_timestamp_seconds End of the last retention "
        "sweep (0 = none yet).\n";
    out += "# TYPE demlab_retention_last_sweep_timestamp_seconds gauge\n";
    out += "demlab_retention_last_sweep_timestamp_seconds " +
           num(static_cast<double>(last_sweep_ms_.load()) / 1000.0) + "\n";
    out +=
        "# HELP demlab_catalog_transaction_work_seconds Synced catalog transactions that "
        "acknowledged a client: their statements, before the COMMIT (the writer's CPU).\n";
    out += "# TYPE demlab_catalog_transaction_work_seconds histogram\n";
    work_.render(out, "demlab_catalog_transaction_work_seconds", "");
    out +=
        "# HELP demlab_catalog_commit_seconds Synced catalog transactions that acknowledged "
        "a client: the COMMIT, i.e. the WAL append and its fsync.\n";
    out += "# TYPE demlab_catalog_commit_seconds histogram\n";
    commit_.render(out, "demlab_catalog_commit_seconds", "");
    out +=
        "# HELP demlab_catalog_commit_wait_seconds Acknowledged catalog writes (submissions, "
        "cancels, ...): from queueing on the writer to their group transaction's commit.\n";
    out += "# TYPE demlab_catalog_commit_wait_seconds histogram\n";
    commit_wait_.render(out, "demlab_catalog_commit_wait_seconds", "");
    std::lock_guard lk(mu_);
    out += "# HELP demlab_jobs_finished_total Jobs that reached a final state since start.\n";
    out += "# TYPE demlab_jobs_finished_total counter\n";
    for (const auto& [st, n] : finished_) {
        out += "demlab_jobs_finished_total{state=\"" + label_escape(st) + "\"} " +
               std::to_string(n) + "\n";
    }
    out += "# HELP demlab_job_duration_seconds Wall time of finished attempts.\n";
    out += "# TYPE demlab_job_duration_seconds histogram\n";
    for (const auto& [st, h] : job_duration_) {
        h.render(out, "demlab_job_duration_seconds", "state=\"" + label_escape(st) + "\"");
    }
    out += "# HELP demlab_http_requests_total HTTP requests by route, method and status.\n";
    out += "# TYPE demlab_http_requests_total counter\n";
    for (const auto& [key, n] : requests_) {
        auto a = key.find('|'), b = key.rfind('|');
        out += "demlab_http_requests_total{route=\"" + label_escape(key.substr(0, a)) +
               "\",method=\"" + key.substr(a + 1, b - a - 1) + "\",code=\"" + key.substr(b + 1) +
               "\"} " + std::to_string(n) + "\n";
    }
    out += "# HELP demlab_http_request_duration_seconds Request latency by route.\n";
    out += "# TYPE demlab_http_request_duration_seconds histogram\n";
    for (const auto& [route, h] : request_latency_) {
        h.render(out, "demlab_http_request_duration_seconds",
                 "route=\"" + label_escape(route) + "\"");
    }
    return out;
}

}  // namespace demlab::server::metrics
