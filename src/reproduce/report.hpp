#pragma once
// The Markdown report of a reproduction: how it was run, the paper's statements beside our values
// with verdicts, the per-shape and per-γo detail, the figures, and what differs from the paper.

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "reproduce/claims.hpp"
#include "reproduce/plan.hpp"

namespace demlab::reproduce {

/// The jobs of one series of the plan ("assembly" for the packings' generation).
struct SeriesTime {
    std::string series;
    std::size_t jobs = 0, read_back = 0;
    double job_seconds = 0.0;  ///< Σ wall time as run (a read-back job's from its payload)
};

struct RunInfo {
    std::string command;
    int workers = 1;
    double wall_time_s = 0.0;
    std::size_t jobs_failed = 0;
    double particle_steps = 0.0;                 ///< Σ particles × steps over the jobs
    double job_seconds = 0.0;                    ///< Σ job wall times
    double steps_per_strain = 0.0;               ///< 1/(γ̇ dt) of the runs (scale-independent)
    std::vector<SeriesTime> series_times;        ///< in the order the plan lists them
    double jobs_wall_s = 0.0;                    ///< the jobs' phase, start to last job
    double analysis_wall_s = 0.0;                ///< reading the payloads back, tables and figures
    std::vector<std::filesystem::path> figures;  ///< relative to the report's directory
    std::string figures_error;
};

/// The report's code-version cell: the one version that made every payload read, or each version
/// with its payload count when a resumed campaign read back runs that other builds made.
std::string describe_code_versions(const std::map<std::string, int>& payloads_by_version);

/// Throws std::runtime_error naming the file when it cannot be written.
void write_report(const std::filesystem::path& file, const Plan& plan, const Measurements& m,
                  const std::vector<Claim>& claims, const RunInfo& info);

}  // namespace demlab::reproduce
