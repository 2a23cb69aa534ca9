#pragma once
// `demlab reproduce`: runs the paper's campaigns at one scale, measures, compares with the paper
// and writes the report, its CSV tables and figures.

#include <filesystem>
#include <ostream>
#include <string>

#include "reproduce/claims.hpp"
#include "reproduce/scale.hpp"

namespace demlab::reproduce {

struct ReproduceOptions {
    Scale scale = Scale::tiny;
    std::filesystem::path out_dir;    ///< payloads, assembly cache, CSV tables
    std::filesystem::path docs_file;  ///< the Markdown report; figures go to its figures/ folder
    int threads = 1;                  ///< worker threads (one job each)
    int packings = 0;                 ///< seeds 1..packings; 0: the scale's own
    /// assembly.generate.sizes of the packings (with_sizes): the paper's cell height by default
    std::string sizes = "paper_cell_height";
    /// assembly.generate.relaxation of the packings (with_relaxation)
    std::string relaxation = "local_damping";
    std::string command;  ///< as typed, for the report
    std::string python = "/usr/bin/python3";
    bool plan_only = false;       ///< print the plan and an estimate, run nothing
    bool reuse_payloads = false;  ///< PoolOptions::reuse_payloads
};

struct ReproduceResult {
    std::vector<Claim> claims;
    std::size_t jobs = 0, failed = 0;
    double wall_time_s = 0.0;
    bool figures_ok = false;
};

/// Throws std::invalid_argument naming the option (--out, --docs, --threads) for bad input.
ReproduceResult reproduce(const ReproduceOptions& options, std::ostream& log);

}  // namespace demlab::reproduce
