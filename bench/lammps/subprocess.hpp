#pragma once
// Runs a child process (LAMMPS) to completion and reports its wall time and CPU time, so that the
// benchmark can quote both for the child exactly as it does for demlab.
#include <filesystem>
#include <string>
#include <vector>

namespace demlab::crosscheck {

struct ChildResult {
    int exit_code = -1;   ///< exit status, or 128 + signal number when killed by a signal
    double wall_s = 0.0;  ///< seconds from fork to reap
    double cpu_s = 0.0;   ///< user + system CPU seconds of the child (getrusage via wait4)
    double user_s = 0.0;  ///< user CPU seconds of the child
};

/// Runs argv[0] (a path, not searched in PATH) with argv in `workdir`, stdin from /dev/null, stdout
/// and stderr appended to `output` (created). `env` entries ("NAME=value") are added to the
/// environment. Throws std::runtime_error if the child cannot be started.
ChildResult run_child(const std::vector<std::string>& argv, const std::filesystem::path& workdir,
                      const std::filesystem::path& output,
                      const std::vector<std::string>& env = {});

}  // namespace demlab::crosscheck
