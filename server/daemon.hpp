#pragma once
// demlabd's process lifecycle: lock the data directory, open and migrate the catalog,
// reconcile work left by an earlier boot, start workers, then listen; on SIGTERM drain.

#include <cstdint>
#include <filesystem>
#include <string>

#include "http/server.hpp"
#include "jobs/job_runner.hpp"
#include "jobs/slurm_executor.hpp"
#include "jobs/worker_pool.hpp"

namespace demlab::server {

struct DaemonConfig {
    std::filesystem::path data_dir = "data";
    http::HttpOptions http;
    jobs::WorkerOptions workers;
    api::ServiceConfig service;
    /// Decoded datasets of succeeded payloads kept for the data endpoint (0: none).
    std::size_t dataset_cache_bytes = 256u << 20;
    std::string sqlite_synchronous = "FULL";
    std::string runner = "real";       ///< "real" (demlab::run::execute) or "fake" (tests only)
    std::string executor = "threads";  ///< "threads" (worker pool) or "slurm" (docs/cluster.md)
    jobs::SlurmOptions slurm;
    jobs::FakeRunnerOptions fake;
    catalog::RetentionPolicy retention;            ///< default: keep everything
    std::int64_t retention_interval_ms = 3600000;  ///< how often the policy runs
};

/// Runs the daemon until SIGTERM/SIGINT; returns the process exit code.
int run_daemon(DaemonConfig cfg);

/// `demlabd user ...` against the data directory's catalog. Returns an exit code.
/// `expires_in_days` > 0 gives the token (and every rotation of it) that lifetime.
int user_add(const std::filesystem::path& data_dir, const std::string& name, bool admin,
             double expires_in_days = 0);
int user_list(const std::filesystem::path& data_dir);
int user_revoke(const std::filesystem::path& data_dir, const std::string& name);

/// `demlabd backup|restore|verify-backup` (docs/operations.md). Return exit codes.
int backup_cmd(const std::filesystem::path& data_dir, const std::filesystem::path& dir,
               const std::string& code_version);
int restore_cmd(const std::filesystem::path& dir, const std::filesystem::path& data_dir);
int verify_backup_cmd(const std::filesystem::path& dir);

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& address);

}  // namespace demlab::server
