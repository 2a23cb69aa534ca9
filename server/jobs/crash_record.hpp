#pragma once
// Which job a worker was running when the process faulted. A daemon-wide stop (kill -9, power
// cut, SIGTERM) is nobody's fault and must not use up any job's crash budget; a fault in a worker
// thread (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT) is charged to the job that thread ran. The
// fatal-signal handler appends the faulting thread's job id to <data>/crashed-jobs, with only
// async-signal-safe calls, then lets the signal kill the process as before; the next boot reads
// the file, charges those jobs (Catalog::recover) and removes it.

#include <filesystem>
#include <set>
#include <string>

namespace demlab::server::jobs {

/// Installs the fatal-signal handlers (once per process) writing to data_dir/crashed-jobs.
void install_crash_record(const std::filesystem::path& data_dir);

/// The job ids recorded by earlier boots (empty when none).
std::set<std::string> read_crash_record(const std::filesystem::path& data_dir);
/// Removes the record, once its jobs have been charged.
void clear_crash_record(const std::filesystem::path& data_dir);

/// While alive, names `job_id` as what this thread runs (the handler reads it).
class CrashScope {
  public:
    explicit CrashScope(const std::string& job_id);
    ~CrashScope();
    CrashScope(const CrashScope&) = delete;
    CrashScope& operator=(const CrashScope&) = delete;
};

}  // namespace demlab::server::jobs
