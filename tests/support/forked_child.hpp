#pragma once
// Runs a piece of a test in a forked child, for tests that kill a process at a chosen moment
// (the fault hooks raise SIGKILL) and then check what the parent can resume.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <functional>

namespace demlab::test {

/// Runs `body` in a child process and returns its wait status: exit 0 when the body returns, 2
/// when it throws, or the signal that ended it; -1 when the child could not be started or waited.
inline int wait_status_of_child(const std::function<void()>& body) {
    const pid_t pid = ::fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        try {
            body();
        } catch (...) {
            ::_exit(2);
        }
        ::_exit(0);
    }
    int status = 0;
    return ::waitpid(pid, &status, 0) == pid ? status : -1;
}

inline bool killed_by_sigkill(int status) {
    return status != -1 && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

}  // namespace demlab::test
