#pragma once
// demlabd's command line: the options that fill a DaemonConfig, the admin subcommands (backup,
// restore, verify-backup, user), and what is derived from them once parsed.
#include <CLI/CLI.hpp>
#include <string>

#include "daemon.hpp"

namespace demlab::server {

/// What the command line sets beside the DaemonConfig itself.
struct DaemonCommandLine {
    std::string data = "data";
    std::string visibility = "lab";
    std::string assembly_cache;  ///< default DATA/assemblies
    std::string slurm_demlab;    ///< default: the demlab next to this demlabd
    std::string log_level = "info", log_format = "auto";
    std::string retain_failed = "keep", retain_succeeded = "keep";
    double retention_interval_s = 3600;
    bool test_faults = false;  ///< arm the crash tests' kill points from DEMLAB_FAULT_*

    // The admin subcommands and their arguments.
    CLI::App *backup = nullptr, *restore = nullptr, *verify = nullptr, *user = nullptr,
             *user_add = nullptr, *user_revoke = nullptr;
    std::string backup_dir, user_name;
    bool admin = false;
    double expires_in_days = 0;
};

/// Every option and subcommand, bound to `cfg` and `cl` (which must outlive the parse).
void add_daemon_command_line(CLI::App& app, DaemonConfig& cfg, DaemonCommandLine& cl);
/// After the parse: retention, the Slurm binary, paths and visibility into `cfg`. Returns what
/// is wrong with the settings ("" when nothing), for an exit with status 2.
std::string complete_config(DaemonConfig& cfg, DaemonCommandLine& cl);

}  // namespace demlab::server
