#pragma once
// `demlab run SPEC -o OUT.h5`: one experiment in this process, no server. demlabd's Slurm
// executor runs it on the nodes with the file options (docs/cluster.md).
#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>

namespace demlab::client {

/// Where a run reads and writes besides its payload.
struct RunFiles {
    std::string checkpoint, assembly_cache, progress, result;
    bool no_resume = false;
    std::int64_t max_steps = 0, max_particles = 0;
};

struct RunCommand {
    CLI::App* app = nullptr;
    std::string spec_path, out_path;
    int threads = 1;
    RunFiles files;
};

void add_run_command(CLI::App& app, RunCommand& c);
/// Exit codes: 0 succeeded, 1 failed (also an invalid spec), 2 interrupted (a checkpoint was
/// written), 3 unreadable file.
int run_run_command(const RunCommand& c);

}  // namespace demlab::client
