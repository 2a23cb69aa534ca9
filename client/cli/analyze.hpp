#pragma once
// `demlab analyze`: campaign analyses over local payload files (fetch them first with
// `demlab fetch`), printed as CSV for scripts and plots.
//   demlab analyze table2 FILE.h5...          Series IV incremental moduli (paper Table 2)
//   demlab analyze fold FILE.h5... [options]  Series III folded, binned, averaged sigma21 curves
//   demlab analyze campaign FILE.h5...        every analysis of Series I-IV as JSON (the
//                                             service's GET /v1/campaigns/{id}/analysis)
//   demlab analyze voids FILE.h5... [--figure PREFIX]  void cells and microbands
//   (analyze_voids.hpp) demlab analyze bands FILE.h5 [options]  Series I shear bands
//   (analyze_bands.hpp)
#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include "cli/analyze_bands.hpp"
#include "cli/analyze_voids.hpp"

namespace demlab::client {

struct AnalyzeCommands {
    CLI::App* table2 = nullptr;
    CLI::App* fold = nullptr;
    CLI::App* campaign = nullptr;
    CLI::App* voids = nullptr;
    VoidsOptions voids_options;
    CLI::App* bands = nullptr;
    BandsOptions bands_options;
    std::vector<std::string> files;
    std::vector<double> edges_pp{-1.0, 0.0};                     // gamma'' D50^2 / gamma
    std::vector<double> edges_p{0.0, 0.1, 0.25, 0.5, 1.0, 2.0};  // |gamma' D50 / gamma|
    std::vector<double> grid{0.001, 0.002, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05};
    std::size_t max_samples = 128;
};

/// Adds `analyze` with its subcommands to the app.
AnalyzeCommands& add_analyze_commands(CLI::App& app, AnalyzeCommands& commands);

/// Runs whichever subcommand was parsed; returns the exit code (0 done, 1 analysis refused the
/// data, 3 unreadable file). Nothing is printed for neither.
int run_analyze(const AnalyzeCommands& commands);

}  // namespace demlab::client
