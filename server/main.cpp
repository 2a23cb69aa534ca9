// demlabd: the demlab job daemon. `demlabd [options]` serves; `demlabd user ...` manages users.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <optional>
#include <thread>

#include "common/log.hpp"
#include "daemon.hpp"
#include "daemon_options.hpp"
#include "store/fault_injection.hpp"
#include "version/code_version.hpp"

namespace {
using demlab::server::DaemonCommandLine;
using demlab::server::DaemonConfig;

// The admin subcommands; nothing when the daemon is to serve.
std::optional<int> run_admin_command(const CLI::App& app, const DaemonConfig& cfg,
                                     const DaemonCommandLine& cl) {
    namespace server = demlab::server;
    if (cl.backup->parsed())
        return server::backup_cmd(cfg.data_dir, cl.backup_dir, demlab::code_version());
    if (cl.restore->parsed()) {
        if (app["--data"]->count() == 0) {
            std::fprintf(stderr,
                         "demlabd restore: --data NEWDATA is required (the new, empty data "
                         "directory to restore into)\n");
            return 2;
        }
        return server::restore_cmd(cl.backup_dir, cfg.data_dir);
    }
    if (cl.verify->parsed()) return server::verify_backup_cmd(cl.backup_dir);
    if (cl.user->parsed()) {
        if (cl.user_add->parsed())
            return server::user_add(cfg.data_dir, cl.user_name, cl.admin, cl.expires_in_days);
        if (cl.user_revoke->parsed()) return server::user_revoke(cfg.data_dir, cl.user_name);
        return server::user_list(cfg.data_dir);
    }
    return std::nullopt;
}
}  // namespace

int main(int argc, char** argv) {
    DaemonConfig cfg;
    cfg.workers.workers = std::max(1u, std::thread::hardware_concurrency());
    cfg.workers.code_version = demlab::code_version();
    cfg.service.code_version = demlab::code_version();
    DaemonCommandLine cl;

    CLI::App app{std::string("demlabd ") + demlab::code_version() +
                 " - the demlab experiment daemon (HTTP API under /v1, see docs/api.md).\n"
                 "Precedence: command line > config file > environment (DEMLAB_*)."};
    app.set_config("--config", "", "config file of 'key = value' lines (keys = long option names)");
    // A misspelt key is an error, not a silently ignored setting ('vizibility = "own"').
    app.allow_config_extras(CLI::config_extras_mode::error);
    // Options of the daemon may follow a subcommand: 'demlabd backup --data DATA DIR'.
    app.fallthrough();
    demlab::server::add_daemon_command_line(app, cfg, cl);
    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        // --help is 0; every bad option, value or config key is 2, which demlabd.service does
        // not restart (CLI11's own codes, 101 and up, would be restarted every RestartSec).
        return app.exit(e) == 0 ? 0 : 2;
    }
    demlab::server::log::configure(*demlab::server::log::parse_level(cl.log_level),
                                   *demlab::server::log::parse_format(cl.log_format));
    if (cl.test_faults) demlab::store::arm_faults(demlab::store::faults_from_environment());
    if (const std::string bad = demlab::server::complete_config(cfg, cl); !bad.empty()) {
        std::fprintf(stderr, "demlabd: %s\n", bad.c_str());
        return 2;
    }
    try {
        if (auto rc = run_admin_command(app, cfg, cl)) return *rc;
        // A certificate or key that cannot serve is a bad setting (2), found before the data
        // directory is locked or a worker starts.
        if (const auto bad = demlab::server::http::tls_problem(cfg.http); !bad.empty()) {
            std::fprintf(stderr, "demlabd: %s\n", bad.c_str());
            return 2;
        }
        return demlab::server::run_daemon(std::move(cfg));
    } catch (const std::exception& e) {
        std::fprintf(stderr, "demlabd: %s\n", e.what());
        return 3;
    }
}
