#pragma once
// The Markdown report of a reproduction: how it was run, the paper's statements beside our values
// with verdicts, the per-shape and per-γo detail, the figures, and what differs from the paper.

#include <filesystem>
#include <string>
#include <vector>

#include "reproduce/claims.hpp"
#include "reproduce/plan.hpp"

namespace demlab::reproduce {

struct RunInfo {
    std::string command;
    int workers = 1;
    double wall_time_s = 0.0;
    std::size_t jobs_failed = 0;
    double particle_steps = 0.0;                 ///< Σ particles × steps over the jobs
    double job_seconds = 0.0;                    ///< Σ job wall times
    double steps_per_strain = 0.0;               ///< 1/(γ̇ dt) of the runs (scale-independent)
    std::vector<std::filesystem::path> figures;  ///< relative to the report's directory
    std::string figures_error;
};

/// Throws std::runtime_error naming the file when it cannot be written.
void write_report(const std::filesystem::path& file, const Plan& plan, const Measurements& m,
                  const std::vector<Claim>& claims, const RunInfo& info);

}  // namespace demlab::reproduce
