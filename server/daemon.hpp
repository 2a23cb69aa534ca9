#pragma once
// demlabd's process lifecycle: lock the data directory, open and migrate the catalog,
// reconcile work left by an earlier boot, start workers, then listen; on SIGTERM drain.

#include <cstdint>
#include <filesystem>
#include <string>

#include "http/server.hpp"
#include "jobs/job_runner.hpp"
#include "jobs/worker_pool.hpp"

namespace demlab::server {

struct DaemonConfig {
    std::filesystem::path data_dir = "data";
    http::HttpOptions http;
    jobs::WorkerOptions workers;
    api::ServiceConfig service;
    std::string sqlite_synchronous = "FULL";
    std::string runner = "real";  ///< "real" (demlab::run::execute) or "fake" (tests only)
    jobs::FakeRunnerOptions fake;
};

/// Runs the daemon until SIGTERM/SIGINT; returns the process exit code.
int run_daemon(DaemonConfig cfg);

/// `demlabd user ...` against the data directory's catalog. Returns an exit code.
int user_add(const std::filesystem::path& data_dir, const std::string& name, bool admin);
int user_list(const std::filesystem::path& data_dir);
int user_revoke(const std::filesystem::path& data_dir, const std::string& name);

/// True for 127.0.0.0/8, ::1 and "localhost".
bool is_loopback(const std::string& address);

}  // namespace demlab::server
