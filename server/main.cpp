// demlabd: the demlab job daemon. `demlabd [options]` serves; `demlabd user ...` manages users.
#include <CLI/CLI.hpp>
#include <filesystem>
#include <thread>

#include "common/log.hpp"
#include "daemon.hpp"
#include "ops/retention.hpp"
#include "store/fault_injection.hpp"
#include "version/code_version.hpp"

int main(int argc, char** argv) {
    using demlab::server::DaemonConfig;
    DaemonConfig cfg;
    cfg.workers.workers = std::max(1u, std::thread::hardware_concurrency());
    cfg.workers.code_version = demlab::code_version();
    cfg.service.code_version = demlab::code_version();
    std::string data = "data";
    std::string visibility = "lab";
    std::string assembly_cache;

    CLI::App app{std::string("demlabd ") + demlab::code_version() +
                 " - the demlab experiment daemon (HTTP API under /v1, see docs/api.md).\n"
                 "Precedence: command line > config file > environment (DEMLAB_*)."};
    app.set_config("--config", "", "config file of 'key = value' lines (keys = long option names)");
    // A misspelt key is an error, not a silently ignored setting ('vizibility = "own"').
    app.allow_config_extras(CLI::config_extras_mode::error);
    // Options of the daemon may follow a subcommand: 'demlabd backup --data DATA DIR'.
    app.fallthrough();
    app.add_option("--data", data, "data directory (catalog, payloads, checkpoints)")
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
    bool test_faults = false;
    app.add_flag("--test-faults-from-environment", test_faults)->group("");
    app.add_option("--max-wall-time-s", cfg.workers.max_wall_time_s, "per-job wall time (0 = none)")
        ->envname("DEMLAB_MAX_WALL_TIME_S")
        ->check(CLI::NonNegativeNumber)
        ->capture_default_str();
    app.add_option("--runner-threads", cfg.workers.runner_threads, "force-loop threads per job")
        ->envname("DEMLAB_RUNNER_THREADS")
        ->check(CLI::Range(1, 256))
        ->capture_default_str();
    app.add_option("--assembly-cache", assembly_cache,
                   "assembly cache dir (default DATA/assemblies)")
        ->envname("DEMLAB_ASSEMBLY_CACHE");
    app.add_option("--visibility", visibility, "lab: users see all jobs; own: only theirs")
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

    // --- executor: where jobs run (docs/cluster.md) ---
    app.add_option("--executor", cfg.executor,
                   "threads (worker threads in this process) or slurm (sbatch to a cluster)")
        ->envname("DEMLAB_EXECUTOR")
        ->check(CLI::IsMember({"threads", "slurm"}))
        ->capture_default_str();
    auto& sl = cfg.slurm;
    std::string slurm_demlab;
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
    app.add_option("--slurm-demlab", slurm_demlab,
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

    std::string log_level = "info", log_format = "auto";
    app.add_option("--log-level", log_level, "least severe event logged: debug, info, warn, error")
        ->envname("DEMLAB_LOG_LEVEL")
        ->check(CLI::IsMember({"debug", "info", "warn", "error"}))
        ->capture_default_str();
    app.add_option("--log-format", log_format,
                   "stderr log lines: json (one object per event), text, or auto (json unless "
                   "stderr is a terminal)")
        ->envname("DEMLAB_LOG_FORMAT")
        ->check(CLI::IsMember({"auto", "json", "text"}))
        ->capture_default_str();
    std::string retain_failed = "keep", retain_succeeded = "keep";
    app.add_option("--retention-failed-days", retain_failed,
                   "delete the files (partial payload, checkpoint) of failed and cancelled jobs "
                   "this many days after they finished; 'keep' = never")
        ->envname("DEMLAB_RETENTION_FAILED_DAYS")
        ->capture_default_str();
    app.add_option("--retention-succeeded-days", retain_succeeded,
                   "delete the payloads of succeeded jobs this many days after they finished "
                   "(summaries stay); 'keep' = never")
        ->envname("DEMLAB_RETENTION_SUCCEEDED_DAYS")
        ->capture_default_str();
    double retention_interval_s = 3600;
    app.add_option("--retention-interval-s", retention_interval_s,
                   "how often the retention policy runs")
        ->envname("DEMLAB_RETENTION_INTERVAL_S")
        ->check(CLI::Range(0.05, 604800.0))
        ->capture_default_str();

    std::string backup_dir;
    auto* backup = app.add_subcommand(
        "backup",
        "consistent copy of DATA (catalog + finished payloads + manifest.json) into DIR; "
        "safe while the daemon runs");
    backup->add_option("dir", backup_dir, "new or empty backup directory")->required();
    auto* restore = app.add_subcommand(
        "restore", "verify the backup DIR and restore it into --data (new or empty)");
    restore->add_option("dir", backup_dir, "backup directory")->required();
    auto* verify = app.add_subcommand("verify-backup", "verify the backup DIR without restoring");
    verify->add_option("dir", backup_dir, "backup directory")->required();

    auto* user = app.add_subcommand("user", "manage users and bearer tokens in DATA's catalog");
    user->require_subcommand(1);
    std::string uname;
    bool admin = false;
    auto* add =
        user->add_subcommand("add", "add a user (or re-issue its token); prints the token once");
    add->add_option("name", uname, "user name")->required();
    add->add_flag("--admin", admin, "give the admin role");
    double expires_in_days = 0;
    add->add_option("--expires-in-days", expires_in_days,
                    "the token expires this many days from now (and each rotation of it, "
                    "'demlab token rotate', lasts as long); default: no expiry")
        ->check(CLI::PositiveNumber);
    user->add_subcommand("list", "list users");
    auto* revoke = user->add_subcommand("revoke", "revoke a user's token");
    revoke->add_option("name", uname, "user name")->required();

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help is 0; every bad option, value or config key is 2, which demlabd.service does
        // not restart (CLI11's own codes, 101 and up, would be restarted every RestartSec).
        return app.exit(e) == 0 ? 0 : 2;
    }
    demlab::server::log::configure(*demlab::server::log::parse_level(log_level),
                                   *demlab::server::log::parse_format(log_format));
    if (test_faults) demlab::store::arm_faults(demlab::store::faults_from_environment());
    try {
        cfg.retention.failed_ms =
            demlab::server::ops::parse_retention_days("--retention-failed-days", retain_failed);
        cfg.retention.succeeded_ms = demlab::server::ops::parse_retention_days(
            "--retention-succeeded-days", retain_succeeded);
    } catch (const std::invalid_argument& e) {
        std::fprintf(stderr, "demlabd: %s\n", e.what());
        return 2;
    }
    cfg.retention_interval_ms = static_cast<std::int64_t>(retention_interval_s * 1000.0);
    if (cfg.executor == "slurm") {
        if (slurm_demlab.empty()) {
            // Installed side by side (cmake --install), demlab sits next to demlabd.
            std::error_code ec;
            auto self = std::filesystem::read_symlink("/proc/self/exe", ec);
            auto next = self.parent_path() / "demlab";
            if (!ec && std::filesystem::exists(next)) slurm_demlab = next.string();
        }
        cfg.slurm.demlab_binary = slurm_demlab;
        std::string bad = demlab::server::jobs::validate(cfg.slurm);
        if (!bad.empty()) {
            std::fprintf(stderr, "demlabd: %s\n", bad.c_str());
            return 2;
        }
    }
    cfg.data_dir = data;
    cfg.service.visibility_own = visibility == "own";
    cfg.workers.assembly_cache = assembly_cache.empty() ? cfg.data_dir / "assemblies"
                                                        : std::filesystem::path(assembly_cache);
    try {
        if (backup->parsed()) {
            return demlab::server::backup_cmd(cfg.data_dir, backup_dir, demlab::code_version());
        }
        if (restore->parsed()) {
            if (app["--data"]->count() == 0) {
                std::fprintf(stderr,
                             "demlabd restore: --data NEWDATA is required (the new, empty data "
                             "directory to restore into)\n");
                return 2;
            }
            return demlab::server::restore_cmd(backup_dir, cfg.data_dir);
        }
        if (verify->parsed()) return demlab::server::verify_backup_cmd(backup_dir);
        if (user->parsed()) {
            if (add->parsed())
                return demlab::server::user_add(cfg.data_dir, uname, admin, expires_in_days);
            if (revoke->parsed()) return demlab::server::user_revoke(cfg.data_dir, uname);
            return demlab::server::user_list(cfg.data_dir);
        }
        // A certificate or key that cannot serve is a bad setting (2), found before the data
        // directory is locked or a worker starts.
        if (const auto bad = demlab::server::http::tls_problem(cfg.http); !bad.empty()) {
            std::fprintf(stderr, "demlabd: %s\n", bad.c_str());
            return 2;
        }
        return demlab::server::run_daemon(std::move(cfg));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "demlabd: %s\n", e.what());
        return 3;
    }
}
