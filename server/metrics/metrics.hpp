#pragma once
// Hand-written Prometheus text exposition (version 0.0.4): counters, gauges and fixed-bucket
// histograms. No job ids in labels (unbounded cardinality); routes are templates.

#include <atomic>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

namespace demlab::server::metrics {

/// Cumulative histogram with fixed upper bounds (seconds).
class Histogram {
  public:
    explicit Histogram(std::vector<double> bounds);
    void observe(double v);
    /// Appends `name_bucket{labels,le=..}`, `name_sum`, `name_count` lines.
    void render(std::string& out, const std::string& name, const std::string& labels) const;

  private:
    std::vector<double> bounds_;
    mutable std::mutex mu_;
    std::vector<std::uint64_t> counts_;  // per bucket, non-cumulative; last = +Inf
    double sum_ = 0;
    std::uint64_t count_ = 0;
};

class Registry {
  public:
    Registry();
    void observe_request(const std::string& route, const std::string& method, int status,
                         double seconds);
    void observe_job(const std::string& final_state, double seconds);
    /// A synced catalog transaction that acknowledged clients: its statements' time, its COMMIT
    /// (the fsync floor) and each acknowledged write's wait from queueing to that commit.
    void observe_commit(double work_s, double commit_s, const std::vector<double>& waits_s);
    void count_submitted(std::uint64_t n) { submitted_ += n; }
    /// Retention sweeps: jobs and bytes released, time of the last sweep (ms since epoch).
    void count_purged(std::uint64_t jobs, std::uint64_t bytes, std::int64_t sweep_ms) {
        purged_jobs_ += jobs;
        purged_bytes_ += bytes;
        last_sweep_ms_ = sweep_ms;
    }
    /// Sum of particle-steps/s over running jobs, set by the worker pool.
    void set_particle_steps_per_s(double v) { pss_.store(v); }

    struct Snapshot {
        std::vector<std::pair<std::string, std::int64_t>> jobs_by_state;
        std::int64_t running_workers = 0, workers = 0;
    };
    std::string render(const Snapshot& s) const;

  private:
    mutable std::mutex mu_;
    std::map<std::string, Histogram> request_latency_;  // by route
    std::map<std::string, std::uint64_t> requests_;     // "route|method|code"
    std::map<std::string, Histogram> job_duration_;     // by final state
    std::map<std::string, std::uint64_t> finished_;
    Histogram work_;         // the statements of synced transactions
    Histogram commit_;       // synced COMMIT statements
    Histogram commit_wait_;  // acknowledged catalog writes, queueing to commit
    std::atomic<std::uint64_t> submitted_{0};
    std::atomic<double> pss_{0};
    std::atomic<std::uint64_t> purged_jobs_{0}, purged_bytes_{0};
    std::atomic<std::int64_t> last_sweep_ms_{0};
};

/// Escapes a label value (backslash, quote, newline).
std::string label_escape(const std::string& v);

}  // namespace demlab::server::metrics
