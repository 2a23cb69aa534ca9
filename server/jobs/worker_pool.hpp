#pragma once
// N worker threads that claim jobs from the catalog and run them through a JobRunner. Workers
// never hold SQLite handles: every change goes through the catalog's writer. A monitor thread
// renews leases, propagates cancels recorded in the catalog to running jobs, and enforces the
// per-job wall-time limit.

#include <atomic>
#include <condition_variable>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "catalog/catalog.hpp"
#include "jobs/job_runner.hpp"
#include "metrics/metrics.hpp"

namespace demlab::server::jobs {

struct WorkerOptions {
    int workers = 1;
    std::filesystem::path data_dir;        ///< payloads/ and checkpoints/ live here
    std::filesystem::path assembly_cache;  ///< passed to the runner
    std::string boot_id;
    int max_attempts = 3;           ///< system errors retried until this many attempts
    std::int64_t lease_ms = 30000;  ///< attempt lease, renewed every lease/3
    std::int64_t max_steps = 0;     ///< per-job limit passed to the runner (0 = none)
    /// Per-job limit passed to the runner (0 = none); submissions are held to it too.
    std::int64_t max_particles = 200000;
    double max_wall_time_s = 172800;  ///< per-job wall-time limit, 48 h (0 = none)
    /// Keep the partial payload and checkpoint of a job that ended cancelled or failed (for an
    /// operator's post-mortem); by default they are deleted.
    bool keep_failed_files = false;
    /// Disk the stored Series IV stages may take in the assembly cache, the least recently used
    /// going first (0 = no bound): their keys hold the code version, so without a bound every
    /// upgrade and every spec no one runs again leaves its stages (about 4 MB each at 10,020
    /// disks) for good.
    std::uint64_t stage_cache_bytes = std::uint64_t{2} << 30;
    /// Jobs of one owner running at once (0 = no cap): one user's campaign of hundreds must not
    /// take every worker while others wait (the fair-share order alone only interleaves claims).
    int max_running_per_user = 0;
    int runner_threads = 1;       ///< force-loop threads per job
    int progress_event_ms = 500;  ///< at most one progress event per job per this interval
    std::string code_version;
};

/// What the HTTP layer may ask of the workers.
class JobControl {
  public:
    virtual ~JobControl() = default;
    virtual void notify_new_work() = 0;
    virtual void cancel(const std::string& job_id) = 0;
    virtual int busy_workers() const = 0;
    virtual int worker_count() const = 0;
};

class WorkerPool final : public JobControl {
  public:
    WorkerPool(catalog::Catalog& catalog, JobRunner& runner, metrics::Registry& metrics,
               WorkerOptions options);
    ~WorkerPool();

    void start();
    void notify_new_work() override;
    void cancel(const std::string& job_id) override;
    int busy_workers() const override;
    int worker_count() const override { return options_.workers; }

    /// SIGTERM: running jobs checkpoint and go back to the queue; no new claims.
    void drain();
    /// Waits for workers (after drain) and joins every thread.
    void join();

  private:
    struct Running;
    class Control;
    void worker_loop(int index);
    void monitor_loop();
    void run_one(catalog::Claim claim);
    // The pieces of run_one: where an attempt's files go, and how each ending is committed
    // (each returns the job's final state for the metrics).
    run::Options attempt_options(const catalog::Claim& claim) const;
    std::string commit_success(const catalog::Claim& claim, const run::Options& opt,
                               const run::Result& res);
    std::string commit_stop(const catalog::Claim& claim, const Running& r,
                            const std::function<void()>& discard_files);

    catalog::Catalog& catalog_;
    JobRunner& runner_;
    metrics::Registry& metrics_;
    WorkerOptions options_;
    mutable std::mutex mu_;
    std::condition_variable cv_;
    bool stop_ = false;
    std::uint64_t wake_ = 0;
    std::map<std::string, std::shared_ptr<Running>> running_;
    std::map<std::string, int> running_per_owner_;  ///< guarded by mu_
    /// Held from choosing whom to skip until the claim is counted: two workers claiming at once
    /// must not both take an owner's last free slot.
    std::mutex claim_mu_;
    std::optional<catalog::Claim> claim_within_caps();
    std::vector<std::thread> threads_;
    std::thread monitor_;
};

}  // namespace demlab::server::jobs
