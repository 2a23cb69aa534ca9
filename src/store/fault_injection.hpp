#pragma once
// Kill points for the crash tests: SIGKILL at chosen moments inside the store's commits, which no
// timer hits reliably. Nothing arms them unless a process asks: a test's forked child calls
// arm_faults(), and demlabd does so from the environment only when started with
// --test-faults-from-environment. Unarmed, a kill point costs one atomic load.

#include <string>

namespace demlab::store {

struct FaultPlan {
    /// Kill inside the N-th payload commit that has a journal (counted from arming; 0: never),
    /// half-way through writing the journal's pages into the file (the file is then torn; only
    /// the journal can repair it), or, with `early`, before the journal is written.
    int kill_in_journalled_commit = 0;
    bool early = false;
    /// Kill half-way through a copy_file_atomically whose target's file name contains this
    /// text ("": never).
    std::string kill_in_copy_matching;
};

/// Replaces the process's plan (and restarts the commit count).
void arm_faults(const FaultPlan& plan);

/// A plan that kills in a journalled commit: "N" (half-way through its pages) or "N:early".
FaultPlan kill_in_flush(const std::string& point);

/// The plan that DEMLAB_FAULT_KILL_IN_FLUSH (N, or N:early) and DEMLAB_FAULT_KILL_IN_COPY (TEXT)
/// describe; empty when neither is set.
FaultPlan faults_from_environment();

namespace fault {
/// For the journal driver: the write after which the current journalled commit of `writes`
/// pages kills the process (-1: before the journal; -2: no kill).
int kill_point_in_commit(std::size_t writes);
/// For copy_file_atomically: whether copying to a file of this name kills the process.
bool kill_in_copy(const std::string& target_file_name);
}  // namespace fault

}  // namespace demlab::store
