#pragma once
// `demlab export SOURCE --format FMT [-o OUT] [--snapshot K]`: the CLI side of
// src/interop/export.hpp (option parsing, fetching SOURCE when it is a job id).
#include <CLI/CLI.hpp>
#include <optional>
#include <string>

namespace demlab::client {

struct ExportOptions {
    std::string source;  ///< a payload .h5, or a job id to fetch first
    std::string format;
    std::string out;
    std::optional<int> snapshot;
    bool ascii = false;  ///< vtk: ASCII arrays
};

/// Adds the subcommand to `app`, filling `opts` when parsed.
CLI::App* add_export_command(CLI::App& app, ExportOptions& opts);

/// Runs the export; returns the exit code (0 ok, 1 failed, 3 bad input). A job id is fetched
/// (SHA-256 verified) to `<id>.h5` in OUT's directory (the current one without -o) and kept, as
/// an XDMF sidecar needs it beside it.
int run_export(const ExportOptions& opts, const std::string& server, const std::string& token);

}  // namespace demlab::client
