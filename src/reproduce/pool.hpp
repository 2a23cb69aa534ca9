#pragma once
// Runs the jobs of a plan in this process through run::execute, on up to `workers` threads, each
// job single-threaded. A job starts only after the job it waits for (Job::after) has ended; the
// results do not depend on the order, so any number of workers gives the same payloads.

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "reproduce/plan.hpp"

namespace demlab::reproduce {

struct JobOutcome {
    std::filesystem::path payload;
    bool ok = false;
    std::string error;  ///< the run error (code: message) when !ok
    double wall_time_s = 0.0;
    std::int64_t steps = 0;      ///< the experiment's steps (a Series IV branch: its stage's too)
    std::int64_t steps_run = 0;  ///< the steps this job ran (a branch reuses its stored stage)
    bool reused = false;         ///< read back from a complete payload of the same spec
};

struct PoolOptions {
    std::filesystem::path payload_dir;
    std::filesystem::path assembly_cache;
    int workers = 1;
    /// Read back a job whose payload is already complete with the same spec hash instead of
    /// running it (an analysis change without rerunning the campaign; the payloads say which code
    /// version made them, and the report prints it).
    bool reuse_payloads = false;
    /// Called (serialised) as each job ends: index, job, outcome, jobs ended so far.
    std::function<void(std::size_t, const Job&, const JobOutcome&, std::size_t)> on_done;
};

/// One outcome per job, in plan order. Never throws for a failed run: the outcome says why.
std::vector<JobOutcome> run_jobs(const Plan& plan, const PoolOptions& options);

}  // namespace demlab::reproduce
