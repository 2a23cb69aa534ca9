#pragma once
// How a worker runs one experiment. The daemon uses demlab::run::execute (RealRunner).
// FakeRunner is a test double selected only by `--runner fake`: it sleeps
// through a fixed number of steps, reports progress, honours cancel with a checkpoint and
// resume, and writes a small deterministic payload, so service tests can exercise cancel,
// drain and recovery with exact timing without running physics.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "run/runner.hpp"

namespace demlab::server::jobs {

class JobRunner {
  public:
    virtual ~JobRunner() = default;
    virtual run::Result execute(const nlohmann::json& canonical_spec, const run::Options& options,
                                run::Control& control) = 0;
    virtual std::string name() const = 0;
};

/// demlab::run::execute.
std::unique_ptr<JobRunner> make_real_runner();

struct FakeRunnerOptions {
    int steps = 20;    ///< steps per job
    int step_ms = 50;  ///< sleep per step
    /// A job whose spec has this label faults its worker thread (SIGSEGV) at its third step:
    /// the crash-budget tests' poison job. Empty: none.
    std::string fault_label;
};
std::unique_ptr<JobRunner> make_fake_runner(FakeRunnerOptions options);

}  // namespace demlab::server::jobs
