#pragma once
// `--executor slurm`: instead of running jobs in worker threads, demlabd submits each claimed
// job to Slurm with sbatch (`demlab run` on a node, files on the shared data directory) and
// follows it by polling squeue and the job's files. The daemon stays the only writer of the
// catalog: nodes write a progress file, a result file and an exit-status file, and one
// dispatcher thread turns what it reads into catalog updates. docs/cluster.md has the state
// mapping and the reasoning.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "catalog/catalog.hpp"
#include "jobs/slurm_cli.hpp"
#include "jobs/slurm_job_files.hpp"
#include "jobs/worker_pool.hpp"
#include "metrics/metrics.hpp"

namespace demlab::server::jobs {

struct SlurmOptions {
    std::string partition;      ///< sbatch --partition (empty: the cluster's default)
    std::string account;        ///< sbatch --account (empty: the user's default)
    std::string time_limit;     ///< sbatch --time, Slurm syntax (empty: the partition's default)
    std::string qos;            ///< sbatch --qos
    int cpus = 1;               ///< --cpus-per-task; a spec asking for more numerics.threads wins
    int poll_ms = 1000;         ///< squeue + file poll period
    int max_jobs = 1000;        ///< this daemon's jobs in the cluster at once
    int max_jobs_per_user = 0;  ///< per demlab user; 0 = no per-user cap
    std::filesystem::path demlab_binary;   ///< `demlab` as the nodes see it
    std::string bin_dir;                   ///< directory of sbatch & co.; empty = PATH
    std::vector<std::string> sbatch_args;  ///< extra sbatch options from the daemon's config
    /// How long a job may look finished in Slurm without its exit file before the daemon
    /// decides it died (NFS may show a new file late).
    int exit_grace_ms = 5000;
    int command_timeout_ms = 20000;
};

/// Checks option values; returns a message naming the flag and its allowed values, or "".
std::string validate(const SlurmOptions& o);

class SlurmExecutor final : public JobControl {
  public:
    SlurmExecutor(catalog::Catalog& catalog, metrics::Registry& metrics, WorkerOptions workers,
                  SlurmOptions options);
    ~SlurmExecutor();

    /// Asks the cluster about the configuration (partition known, tools answer). Throws
    /// std::runtime_error naming the flag to fix.
    void check_cluster() const;
    /// Adopts the running jobs of earlier boots, then starts the dispatcher thread.
    void start();
    /// SIGTERM: stop following jobs. Jobs in the cluster keep running; the next boot adopts
    /// them from the catalog and their exit files.
    void stop();

    void notify_new_work() override;
    void cancel(const std::string& job_id) override;
    int busy_workers() const override { return running_.load(); }
    int worker_count() const override { return options_.max_jobs; }

  private:
    using Clock = std::chrono::steady_clock;
    struct Tracked {
        std::string job_id, owner;
        int attempt = 0;
        std::string slurm_id;  ///< empty: submitted by a boot that died before recording it
        SlurmPhase phase = SlurmPhase::unknown;
        bool cancel = false;
        Clock::time_point scancel_at{};  ///< last scancel sent (zero: none)
        Clock::time_point gone_since{};  ///< first seen finished without an exit file
        Clock::time_point started = Clock::now();
        Clock::time_point last_event{};
        std::filesystem::file_time_type progress_mtime{};
        bool pending_reported = false;
    };

    void loop();
    void poll_once();
    void submit_more();
    bool stopping();  ///< stop() was called (under mu_)
    void follow(Tracked& t, const std::map<std::string, QueueEntry>& by_id,
                const std::map<std::string, QueueEntry>& by_name, bool& done);
    void report_progress(Tracked& t);
    /// Final catalog update of an attempt. Returns false while it must wait (e.g. an
    /// interrupted run whose Slurm state is not final yet).
    bool settle(Tracked& t, bool have_phase);
    void finish(Tracked& t, const std::string& state);
    void discard_files_if_ended(const Tracked& t);

    catalog::Catalog& catalog_;
    metrics::Registry& metrics_;
    WorkerOptions workers_;
    SlurmOptions options_;
    SlurmCli cli_;
    std::map<std::string, Tracked> tracked_;  // dispatcher thread only
    std::atomic<int> running_{0};
    Clock::time_point submit_backoff_until_{};
    Clock::time_point last_squeue_warning_{};

    std::mutex mu_;
    std::condition_variable cv_;
    bool stop_ = false;
    bool wake_ = false;
    std::set<std::string> cancels_;
    std::thread thread_;
};

}  // namespace demlab::server::jobs
