#pragma once
// Slurm's command-line tools (sbatch, squeue, scontrol, scancel) as C++ calls. Every command is
// run from an argument vector with fork/execvp and a timeout: no shell ever sees a string built
// from a request, and a hung slurmctld cannot hang the daemon. Parsing of the tools' output is
// kept in pure functions so it is testable without a cluster.

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace demlab::server::jobs {

struct CommandResult {
    int exit_code = -1;  ///< -1: could not start or killed by the timeout
    bool timed_out = false;
    std::string out, err;
    bool ok() const { return exit_code == 0 && !timed_out; }
};

/// Runs argv[0] (looked up in PATH) with the rest as arguments, stdin from /dev/null, and
/// collects stdout and stderr. Kills the child (SIGKILL) after timeout_ms.
CommandResult run_command(const std::vector<std::string>& argv, int timeout_ms);

/// Slurm's job states, folded into what the executor acts on.
enum class SlurmPhase {
    pending,    ///< PENDING, CONFIGURING, REQUEUED, SUSPENDED, ... (not running yet, or paused)
    running,    ///< RUNNING, COMPLETING, STAGE_OUT
    completed,  ///< COMPLETED
    failed,     ///< FAILED, BOOT_FAIL, OUT_OF_MEMORY, DEADLINE
    timeout,    ///< TIMEOUT
    node_fail,  ///< NODE_FAIL
    cancelled,  ///< CANCELLED, PREEMPTED, REVOKED
    unknown,
};
SlurmPhase slurm_phase(const std::string& state);
bool is_terminal(SlurmPhase p);
const char* phase_name(SlurmPhase p);

/// One line of `squeue -h -t all -o "%i|%j|%T|%r"`.
struct QueueEntry {
    std::string slurm_id, name, state, reason;
};
std::vector<QueueEntry> parse_squeue(const std::string& out);

/// `JobState=` of `scontrol show job -o ID` (empty if absent).
std::string parse_scontrol_state(const std::string& out);

struct SbatchRequest {
    std::string script;  ///< path of the batch script
    std::string job_name;
    std::string workdir;
    std::string output;  ///< stdout+stderr file
    std::string partition, account, time_limit, qos;
    int cpus = 1;
    std::vector<std::string> extra;  ///< operator-supplied sbatch options (daemon config only)
};

/// The argument vector of an sbatch call (exposed for tests).
std::vector<std::string> sbatch_argv(const SbatchRequest& r);

struct SlurmCliOptions {
    std::string bin_dir;  ///< where sbatch & co. live; empty = PATH
    int timeout_ms = 20000;
};

class SlurmCli {
  public:
    explicit SlurmCli(SlurmCliOptions o) : o_(std::move(o)) {}
    /// Returns the Slurm job id; throws std::runtime_error with sbatch's message on failure.
    std::string sbatch(const SbatchRequest& r) const;
    /// Every job of the calling user that slurmctld still remembers (pending, running and
    /// finished within MinJobAge). nullopt when squeue fails (controller unreachable).
    std::optional<std::vector<QueueEntry>> squeue() const;
    /// The state of one job, "" when slurmctld no longer knows it, nullopt when scontrol fails.
    std::optional<std::string> job_state(const std::string& slurm_id) const;
    bool scancel(const std::string& slurm_id) const;
    /// True when `scontrol show partition NAME` knows the partition.
    CommandResult show_partition(const std::string& name) const;

  private:
    std::string tool(const char* name) const;
    SlurmCliOptions o_;
};

}  // namespace demlab::server::jobs
