#include "daemon_options.hpp"

#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "ops/retention.hpp"

namespace demlab::server {

namespace {
// Where it serves, and the data it keeps.
void add_listener_options(CLI::App& app, DaemonConfig& cfg, DaemonCommandLine& cl) {
    app.add_option("--data", cl.data, "data directory (catalog, payloads, checkpoints)")
        ->envname("DEMLAB_DATA")
        ->capture_default_str();
    app.add_option("--address", cfg.http.address, "bind address (non-loopback needs users)")
        ->envname("DEMLAB_ADDRESS")
        ->capture_default_str();
    app.add_option("--port", cfg.http.port,
                   "TCP port; 0 picks a free one (written to DATA/demlabd.port)")
        ->envname("DEMLAB_PORT")
        ->capture_default_str();
    auto* tls_cert = app.add_option("--tls-cert", cfg.http.tls_cert_file,
                                    "PEM certificate (chain) of this server: with --tls-key, "
                                    "serve HTTPS only")
                         ->envname("DEMLAB_TLS_CERT");
    auto* tls_key = app.add_option("--tls-key", cfg.http.tls_key_file,
                                   "PEM private key (unencrypted) of --tls-cert's certificate")
                        ->envname("DEMLAB_TLS_KEY");
    tls_cert->needs(tls_key);
    tls_key->needs(tls_cert);
}

// Threads, and the limits that keep the HTTP layer up under load and abuse.
void add_http_options(CLI::App& app, DaemonConfig& cfg, DaemonCommandLine&) {
    app.add_option("--workers", cfg.workers.workers, "worker threads running jobs")
        ->envname("DEMLAB_WORKERS")
        ->check(CLI::Range(1, 1024))
        ->capture_default_str();
    app.add_option("--io-threads", cfg.http.io_threads, "HTTP I/O threads")
        ->envname("DEMLAB_IO_THREADS")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    app.add_option("--handler-threads", cfg.http.handler_threads, "request handler threads")
        ->envname("DEMLAB_HANDLER_THREADS")
        ->check(CLI::Range(1, 1024))
        ->capture_default_str();
    app.add_option("--max-body", cfg.http.max_body_bytes, "largest request body in bytes")
        ->envname("DEMLAB_MAX_BODY")
        ->check(CLI::Range(std::size_t(1024), std::size_t(1) << 32))
        ->capture_default_str();
    app.add_option("--max-header", cfg.http.max_header_bytes, "largest request header in bytes")
        ->envname("DEMLAB_MAX_HEADER")
        ->check(CLI::Range(std::size_t(1024), std::size_t(1) << 20))
        ->capture_default_str();
    app.add_option("--read-timeout-ms", cfg.http.read_timeout_ms, "time to receive a whole request")
        ->envname("DEMLAB_READ_TIMEOUT_MS")
        ->check(CLI::Range(50, 3600000))
        ->capture_default_str();
    app.add_option("--idle-timeout-ms", cfg.http.idle_timeout_ms, "keep-alive idle limit")
        ->envname("DEMLAB_IDLE_TIMEOUT_MS")
        ->check(CLI::Range(50, 3600000))
        ->capture_default_str();
    app.add_option("--max-connections", cfg.http.max_connections, "concurrent connections")
        ->envname("DEMLAB_MAX_CONNECTIONS")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    app.add_option("--max-connections-per-address", cfg.http.max_connections_per_address,
                   "concurrent connections from one client address")
        ->envname("DEMLAB_MAX_CONNECTIONS_PER_ADDRESS")
        ->check(CLI::Range(1, 100000))
        ->capture_default_str();
    app.add_option("--max-body-in-flight", cfg.http.max_body_bytes_in_flight,
                   "bytes of request bodies received at once (503 above)")
        ->envname("DEMLAB_MAX_BODY_IN_FLIGHT")
        ->check(CLI::Range(std::size_t(1) << 20, std::size_t(1) << 36))
        ->capture_default_str();
}

// Admission limits, the runner and its files.
void add_job_options(CLI::App& app, DaemonConfig& cfg, DaemonCommandLine& cl) {
    app.add_option("--max-queued-per-user", cfg.service.max_queued_per_user, "queued jobs per user")
        ->envname("DEMLAB_MAX_QUEUED_PER_USER")
        ->check(CLI::Range(1, 10000000))
        ->capture_default_str();
    app.add_option("--max-running-per-user", cfg.workers.max_running_per_user,
                   "jobs of one user running at once on this daemon's workers (0 = no cap)")
        ->envname("DEMLAB_MAX_RUNNING_PER_USER")
        ->check(CLI::Range(0, 100000))
        ->capture_default_str();
    app.add_option("--max-attempts", cfg.workers.max_attempts, "attempts for system errors")
        ->envname("DEMLAB_MAX_ATTEMPTS")
        ->check(CLI::Range(1, 100))
        ->capture_default_str();
    app.add_option("--max-steps", cfg.workers.max_steps, "per-job step limit (0 = none)")
        ->envname("DEMLAB_MAX_STEPS")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--max-particles", cfg.workers.max_particles,
                   "per-job particle limit, refused at submission (0 = none)")
        ->envname("DEMLAB_MAX_PARTICLES")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--max-stored-bytes-per-user", cfg.service.max_stored_bytes_per_user,
                   "payload bytes one user may keep stored, with what they submit (0 = none)")
        ->envname("DEMLAB_MAX_STORED_BYTES_PER_USER")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--max-payload-bytes", cfg.service.max_payload_bytes,
                   "per-job payload estimated from the spec, refused at submission (0 = none)")
        ->envname("DEMLAB_MAX_PAYLOAD_BYTES")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--dataset-cache-bytes", cfg.dataset_cache_bytes,
                   "decoded datasets kept in memory for GET /v1/results/{id}/data (0 = none)")
        ->envname("DEMLAB_DATASET_CACHE_BYTES")
        ->capture_default_str();
    app.add_flag("--keep-failed-files", cfg.workers.keep_failed_files,
                 "keep the partial payload and checkpoint of cancelled and failed jobs");
    // The crash tests' kill points (store/fault_injection.hpp), armed from DEMLAB_FAULT_* only
    // when asked: an operator's environment never arms them. Not in --help.
    app.add_flag("--test-faults-from-environment", cl.test_faults)->group("");
    app.add_option("--max-wall-time-s", cfg.workers.max_wall_time_s, "per-job wall time (0 = none)")
        ->envname("DEMLAB_MAX_WALL_TIME_S")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--runner-threads", cfg.workers.runner_threads, "force-loop threads per job")
        ->envname("DEMLAB_RUNNER_THREADS")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    app.add_option("--assembly-cache", cl.assembly_cache,
                   "assembly cache dir (default DATA/assemblies)")
        ->envname("DEMLAB_ASSEMBLY_CACHE");
    app.add_option("--stage-cache-bytes", cfg.workers.stage_cache_bytes,
                   "disk the stored Series IV stages may take in the assembly cache, the least "
                   "recently used removed first (0 = no bound)")
        ->envname("DEMLAB_STAGE_CACHE_BYTES")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--visibility", cl.visibility, "lab: users see all jobs; own: only theirs")
        ->envname("DEMLAB_VISIBILITY")
        ->check(CLI::IsMember({"lab", "own"}))
        ->capture_default_str();
    app.add_option("--sqlite-synchronous", cfg.sqlite_synchronous, "FULL or NORMAL (docs/api.md)")
        ->envname("DEMLAB_SQLITE_SYNCHRONOUS")
        ->check(CLI::IsMember({"FULL", "NORMAL"}))
        ->capture_default_str();
    app.add_option("--lease-ms", cfg.workers.lease_ms, "attempt lease length")
        ->envname("DEMLAB_LEASE_MS")
        ->check(CLI::Range(1000, 3600000))
        ->capture_default_str();
    app.add_option("--progress-interval-ms", cfg.workers.progress_event_ms,
                   "at most one progress event per job per interval")
        ->envname("DEMLAB_PROGRESS_INTERVAL_MS")
        ->check(CLI::Range(10, 600000))
        ->capture_default_str();
    app.add_option("--sse-poll-ms", cfg.service.sse_poll_ms,
                   "how often an event stream looks for new events")
        ->envname("DEMLAB_SSE_POLL_MS")
        ->check(CLI::Range(1, 60000))
        ->capture_default_str();
    app.add_option("--sse-keepalive-ms", cfg.service.sse_keepalive_ms,
                   "SSE keep-alive comment period")
        ->envname("DEMLAB_SSE_KEEPALIVE_MS")
        ->check(CLI::Range(100, 600000))
        ->capture_default_str();
    app.add_option("--runner", cfg.runner,
                   "real (demlab::run::execute) or fake (service tests only)")
        ->envname("DEMLAB_RUNNER")
        ->check(CLI::IsMember({"real", "fake"}))
        ->capture_default_str();
    app.add_option("--fake-steps", cfg.fake.steps, "fake runner: steps per job")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    app.add_option("--fake-step-ms", cfg.fake.step_ms, "fake runner: milliseconds per step")
        ->check(CLI::Range(0, 60000))
        ->capture_default_str();
    app.add_option("--fake-fault-label", cfg.fake.fault_label,
                   "fake runner: jobs with this label fault their worker (crash-budget tests)");
}

// Where jobs run (docs/cluster.md).
void add_executor_options(CLI::App& app, DaemonConfig& cfg, DaemonCommandLine& cl) {
    app.add_option("--executor", cfg.executor,
                   "threads (worker threads in this process) or slurm (sbatch to a cluster)")
        ->envname("DEMLAB_EXECUTOR")
        ->check(CLI::IsMember({"threads", "slurm"}))
        ->capture_default_str();
    auto& sl = cfg.slurm;
    app.add_option("--slurm-partition", sl.partition, "sbatch --partition (default: cluster's)")
        ->envname("DEMLAB_SLURM_PARTITION");
    app.add_option("--slurm-account", sl.account, "sbatch --account (default: user's)")
        ->envname("DEMLAB_SLURM_ACCOUNT");
    app.add_option("--slurm-qos", sl.qos, "sbatch --qos")->envname("DEMLAB_SLURM_QOS");
    app.add_option("--slurm-time-limit", sl.time_limit,
                   "sbatch --time per job, e.g. 2:00:00 or 1-00:00:00 (default: partition's)")
        ->envname("DEMLAB_SLURM_TIME_LIMIT");
    app.add_option("--slurm-cpus", sl.cpus,
                   "sbatch --cpus-per-task (force-loop threads; a spec's numerics.threads wins "
                   "when larger)")
        ->envname("DEMLAB_SLURM_CPUS")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    app.add_option("--slurm-poll-ms", sl.poll_ms, "squeue and job-file poll period")
        ->envname("DEMLAB_SLURM_POLL_MS")
        ->check(CLI::Range(100, 600000))
        ->capture_default_str();
    app.add_option("--slurm-max-jobs", sl.max_jobs, "this daemon's jobs in the cluster at once")
        ->envname("DEMLAB_SLURM_MAX_JOBS")
        ->check(CLI::Range(1, 1000000))
        ->capture_default_str();
    app.add_option("--slurm-max-jobs-per-user", sl.max_jobs_per_user,
                   "one demlab user's jobs in the cluster at once (0 = no cap)")
        ->envname("DEMLAB_SLURM_MAX_JOBS_PER_USER")
        ->check(CLI::Range(0, 1000000))
        ->capture_default_str();
    app.add_option("--slurm-demlab", cl.slurm_demlab,
                   "absolute path of the demlab binary on the nodes (default: the demlab next "
                   "to this demlabd)")
        ->envname("DEMLAB_SLURM_DEMLAB");
    app.add_option("--slurm-bin-dir", sl.bin_dir,
                   "directory of sbatch/squeue/scontrol/scancel (default: PATH)")
        ->envname("DEMLAB_SLURM_BIN_DIR");
    app.add_option("--slurm-sbatch-arg", sl.sbatch_args,
                   "extra sbatch option for every job, e.g. --slurm-sbatch-arg=--mem=2G "
                   "(repeatable)")
        ->take_all();
    app.add_option("--slurm-exit-grace-ms", sl.exit_grace_ms,
                   "how long a job may look finished in Slurm without its exit file before it "
                   "counts as lost (shared-storage delay)")
        ->envname("DEMLAB_SLURM_EXIT_GRACE_MS")
        ->check(CLI::Range(0, 600000))
        ->capture_default_str();
}

// Logs, and how long files are kept.
void add_log_and_retention_options(CLI::App& app, DaemonConfig&, DaemonCommandLine& cl) {
    app.add_option("--log-level", cl.log_level,
                   "least severe event logged: debug, info, warn, error")
        ->envname("DEMLAB_LOG_LEVEL")
        ->check(CLI::IsMember({"debug", "info", "warn", "error"}))
        ->capture_default_str();
    app.add_option("--log-format", cl.log_format,
                   "stderr log lines: json (one object per event), text, or auto (json unless "
                   "stderr is a terminal)")
        ->envname("DEMLAB_LOG_FORMAT")
        ->check(CLI::IsMember({"auto", "json", "text"}))
        ->capture_default_str();
    app.add_option("--retention-failed-days", cl.retain_failed,
                   "delete the files (partial payload, checkpoint) of failed and cancelled jobs "
                   "this many days after they finished; 'keep' = never")
        ->envname("DEMLAB_RETENTION_FAILED_DAYS")
        ->capture_default_str();
    app.add_option("--retention-succeeded-days", cl.retain_succeeded,
                   "delete the payloads of succeeded jobs this many days after they finished "
                   "(summaries stay); 'keep' = never")
        ->envname("DEMLAB_RETENTION_SUCCEEDED_DAYS")
        ->capture_default_str();
    app.add_option("--retention-interval-s", cl.retention_interval_s,
                   "how often the retention policy runs")
        ->envname("DEMLAB_RETENTION_INTERVAL_S")
        ->check(CLI::Range(0.05, 604800.0))
        ->capture_default_str();
}

// Commands that act on DATA instead of serving it.
void add_admin_commands(CLI::App& app, DaemonConfig&, DaemonCommandLine& cl) {
    cl.backup = app.add_subcommand(
        "backup",
        "consistent copy of DATA (catalog + finished payloads + manifest.json) into DIR; "
        "safe while the daemon runs");
    cl.backup->add_option("dir", cl.backup_dir, "new or empty backup directory")->required();
    cl.restore = app.add_subcommand(
        "restore", "verify the backup DIR and restore it into --data (new or empty)");
    cl.restore->add_option("dir", cl.backup_dir, "backup directory")->required();
    cl.verify = app.add_subcommand("verify-backup", "verify the backup DIR without restoring");
    cl.verify->add_option("dir", cl.backup_dir, "backup directory")->required();

    cl.user = app.add_subcommand("user", "manage users and bearer tokens in DATA's catalog");
    cl.user->require_subcommand(1);
    cl.user_add =
        cl.user->add_subcommand("add", "add a user (or re-issue its token); prints the token once");
    cl.user_add->add_option("name", cl.user_name, "user name")->required();
    cl.user_add->add_flag("--admin", cl.admin, "give the admin role");
    cl.user_add
        ->add_option("--expires-in-days", cl.expires_in_days,
                     "the token expires this many days from now (and each rotation of it, "
                     "'demlab token rotate', lasts as long); default: no expiry")
        ->check(CLI::PositiveNumber);
    cl.user->add_subcommand("list", "list users");
    cl.user_revoke = cl.user->add_subcommand("revoke", "revoke a user's token");
    cl.user_revoke->add_option("name", cl.user_name, "user name")->required();
}

}  // namespace

void add_daemon_command_line(CLI::App& app, DaemonConfig& cfg, DaemonCommandLine& cl) {
    add_listener_options(app, cfg, cl);
    add_http_options(app, cfg, cl);
    add_job_options(app, cfg, cl);
    add_executor_options(app, cfg, cl);
    add_log_and_retention_options(app, cfg, cl);
    add_admin_commands(app, cfg, cl);
}

std::string complete_config(DaemonConfig& cfg, DaemonCommandLine& cl) {
    try {
        cfg.retention.failed_ms =
            ops::parse_retention_days("--retention-failed-days", cl.retain_failed);
        cfg.retention.succeeded_ms =
            ops::parse_retention_days("--retention-succeeded-days", cl.retain_succeeded);
    } catch (const std::invalid_argument& e) {
        return e.what();
    }
    cfg.retention_interval_ms = static_cast<std::int64_t>(cl.retention_interval_s * 1000.0);
    if (cfg.executor == "slurm") {
        if (cl.slurm_demlab.empty()) {
            // Installed side by side (cmake --install), demlab sits next to demlabd.
            std::error_code ec;
            auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
            auto next = self.parent_path() / "demlab";
            if (!ec && std::filesystem::exists(next)) cl.slurm_demlab = next.string();
        }
        cfg.slurm.demlab_binary = cl.slurm_demlab;
        if (std::string bad = jobs::validate(cfg.slurm); !bad.empty()) return bad;
    }
    cfg.data_dir = cl.data;
    cfg.service.visibility_own = cl.visibility == "own";
    cfg.workers.assembly_cache = cl.assembly_cache.empty()
                                     ? cfg.data_dir / "assemblies"
                                     : std::filesystem::path(cl.assembly_cache);
    return "";
}

}  // namespace demlab::server
