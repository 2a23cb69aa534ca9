#include "jobs/slurm_cli.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <sstream>
#include <stdexcept>

extern char** environ;

namespace demlab::server::jobs {

namespace {

std::string trim(std::string s) {
    while (!s.empty() && (s.back() == '\n' || s.back() == '\r' || s.back() == ' ')) s.pop_back();
    return s;
}

}  // namespace

CommandResult run_command(const std::vector<std::string>& argv, int timeout_ms) {
    CommandResult r;
    if (argv.empty()) return r;
    int out_pipe[2], err_pipe[2];
    if (::pipe2(out_pipe, O_CLOEXEC) != 0) {
        r.err = std::string("pipe: ") + std::strerror(errno);
        return r;
    }
    if (::pipe2(err_pipe, O_CLOEXEC) != 0) {
        ::close(out_pipe[0]);
        ::close(out_pipe[1]);
        r.err = std::string("pipe: ") + std::strerror(errno);
        return r;
    }
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_adddup2(&fa, out_pipe[1], 1);
    posix_spawn_file_actions_adddup2(&fa, err_pipe[1], 2);
    // The daemon blocks SIGTERM/SIGINT in every thread and ignores SIGPIPE; a child must not
    // inherit either, or scancel-style signals and broken pipes would not reach it.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t none, defaults;
    sigemptyset(&none);
    sigemptyset(&defaults);
    sigaddset(&defaults, SIGPIPE);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    pid_t pid = 0;
    int rc = posix_spawnp(&pid, args[0], &fa, &attr, args.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    ::close(out_pipe[1]);
    ::close(err_pipe[1]);
    if (rc != 0) {
        ::close(out_pipe[0]);
        ::close(err_pipe[0]);
        r.err = "cannot run " + argv[0] + ": " + std::strerror(rc);
        return r;
    }
    auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    std::array<pollfd, 2> fds{{{out_pipe[0], POLLIN, 0}, {err_pipe[0], POLLIN, 0}}};
    int open_fds = 2;
    char buf[4096];
    while (open_fds > 0) {
        auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                        deadline - std::chrono::steady_clock::now())
                        .count();
        if (left <= 0) {
            r.timed_out = true;
            ::kill(pid, SIGKILL);
            break;
        }
        int n = ::poll(fds.data(), fds.size(), static_cast<int>(left));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) continue;
        for (std::size_t i = 0; i < fds.size(); ++i) {
            if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
            ssize_t k = ::read(fds[i].fd, buf, sizeof buf);
            if (k > 0) {
                (i == 0 ? r.out : r.err).append(buf, static_cast<std::size_t>(k));
            } else if (k == 0 || errno != EINTR) {
                ::close(fds[i].fd);
                fds[i].fd = -1;
                --open_fds;
            }
        }
    }
    for (auto& f : fds) {
        if (f.fd >= 0) ::close(f.fd);
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (!r.timed_out) {
        r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    return r;
}

SlurmPhase slurm_phase(const std::string& s) {
    // squeue prints long names (RUNNING), scontrol too; some versions add a suffix such as
    // "CANCELLED by 0", so compare the first word only.
    std::string w = s.substr(0, s.find(' '));
    if (w == "PENDING" || w == "CONFIGURING" || w == "REQUEUED" || w == "REQUEUE_HOLD" ||
        w == "REQUEUE_FED" || w == "RESV_DEL_HOLD" || w == "SUSPENDED" || w == "STOPPED" ||
        w == "RESIZING" || w == "SIGNALING") {
        return SlurmPhase::pending;
    }
    if (w == "RUNNING" || w == "COMPLETING" || w == "STAGE_OUT") return SlurmPhase::running;
    if (w == "COMPLETED") return SlurmPhase::completed;
    if (w == "FAILED" || w == "BOOT_FAIL" || w == "OUT_OF_MEMORY" || w == "DEADLINE") {
        return SlurmPhase::failed;
    }
    if (w == "TIMEOUT") return SlurmPhase::timeout;
    if (w == "NODE_FAIL") return SlurmPhase::node_fail;
    if (w == "CANCELLED" || w == "PREEMPTED" || w == "REVOKED") return SlurmPhase::cancelled;
    return SlurmPhase::unknown;
}

bool is_terminal(SlurmPhase p) {
    return p != SlurmPhase::pending && p != SlurmPhase::running && p != SlurmPhase::unknown;
}

const char* phase_name(SlurmPhase p) {
    switch (p) {
        case SlurmPhase::pending:
            return "pending";
        case SlurmPhase::running:
            return "running";
        case SlurmPhase::completed:
            return "completed";
        case SlurmPhase::failed:
            return "failed";
        case SlurmPhase::timeout:
            return "timeout";
        case SlurmPhase::node_fail:
            return "node_fail";
        case SlurmPhase::cancelled:
            return "cancelled";
        case SlurmPhase::unknown:
            break;
    }
    return "unknown";
}

std::vector<QueueEntry> parse_squeue(const std::string& out) {
    std::vector<QueueEntry> rows;
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) {
        line = trim(line);
        if (line.empty()) continue;
        QueueEntry e;
        std::size_t a = line.find('|');
        std::size_t b = a == std::string::npos ? a : line.find('|', a + 1);
        std::size_t c = b == std::string::npos ? b : line.find('|', b + 1);
        if (b == std::string::npos) continue;
        e.slurm_id = line.substr(0, a);
        e.name = line.substr(a + 1, b - a - 1);
        e.state = line.substr(b + 1, c == std::string::npos ? std::string::npos : c - b - 1);
        if (c != std::string::npos) e.reason = line.substr(c + 1);
        rows.push_back(std::move(e));
    }
    return rows;
}

std::string parse_scontrol_state(const std::string& out) {
    auto p = out.find("JobState=");
    if (p == std::string::npos) return {};
    p += 9;
    auto e = out.find_first_of(" \n", p);
    return out.substr(p, e == std::string::npos ? std::string::npos : e - p);
}

std::vector<std::string> sbatch_argv(const SbatchRequest& r) {
    std::vector<std::string> a = {"sbatch", "--parsable", "--job-name=" + r.job_name,
                                  "--chdir=" + r.workdir, "--output=" + r.output, "--nodes=1",
                                  "--ntasks=1", "--cpus-per-task=" + std::to_string(r.cpus),
                                  // demlabd, not Slurm, decides about a retry: it counts the
                                  // attempt, resubmits, and the new job resumes from the
                                  // checkpoint. A Slurm-side requeue would rerun the same
                                  // attempt behind the catalog's back.
                                  "--no-requeue"};
    if (!r.partition.empty()) a.push_back("--partition=" + r.partition);
    if (!r.account.empty()) a.push_back("--account=" + r.account);
    if (!r.time_limit.empty()) a.push_back("--time=" + r.time_limit);
    if (!r.qos.empty()) a.push_back("--qos=" + r.qos);
    for (const auto& x : r.extra) a.push_back(x);
    a.push_back(r.script);
    return a;
}

std::string SlurmCli::tool(const char* name) const {
    return o_.bin_dir.empty() ? std::string(name) : o_.bin_dir + "/" + name;
}

std::string SlurmCli::sbatch(const SbatchRequest& req) const {
    auto argv = sbatch_argv(req);
    argv[0] = tool("sbatch");
    auto r = run_command(argv, o_.timeout_ms);
    if (!r.ok()) {
        throw std::runtime_error(r.timed_out
                                     ? "sbatch timed out"
                                     : "sbatch failed (exit " + std::to_string(r.exit_code) +
                                           "): " + trim(r.err));
    }
    // --parsable prints "ID" or "ID;cluster".
    std::string id = trim(r.out);
    id = id.substr(0, id.find(';'));
    if (id.empty() || id.find_first_not_of("0123456789") != std::string::npos) {
        throw std::runtime_error("sbatch printed no job id: '" + trim(r.out) + "'");
    }
    return id;
}

std::optional<std::vector<QueueEntry>> SlurmCli::squeue() const {
    auto r = run_command({tool("squeue"), "--me", "-h", "-t", "all", "-o", "%i|%j|%T|%r"},
                         o_.timeout_ms);
    if (!r.ok()) return std::nullopt;
    return parse_squeue(r.out);
}

std::optional<std::string> SlurmCli::job_state(const std::string& slurm_id) const {
    auto r = run_command({tool("scontrol"), "show", "job", "-o", slurm_id}, o_.timeout_ms);
    if (r.ok()) return parse_scontrol_state(r.out);
    // A purged job: "slurm_load_jobs error: Invalid job id specified".
    if (!r.timed_out && r.err.find("Invalid job id") != std::string::npos) return std::string();
    return std::nullopt;
}

bool SlurmCli::scancel(const std::string& slurm_id) const {
    return run_command({tool("scancel"), slurm_id}, o_.timeout_ms).ok();
}

CommandResult SlurmCli::show_partition(const std::string& name) const {
    return run_command({tool("scontrol"), "show", "partition", name}, o_.timeout_ms);
}

}  // namespace demlab::server::jobs
