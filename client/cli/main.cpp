// demlab: command-line client of demlabd, plus `demlab run` (in-process, no server).
#include <CLI/CLI.hpp>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <string>

#include "cli/analyze.hpp"
#include "cli/exit_codes.hpp"
#include "cli/export_command.hpp"
#include "cli/http_client.hpp"
#include "cli/job_commands.hpp"
#include "cli/reproduce_command.hpp"
#include "cli/run_command.hpp"
#include "cli/suggest.hpp"
#include "version/code_version.hpp"

using demlab::client::ConnectionError;
using demlab::client::HttpClient;
using demlab::client::k_failed;
using demlab::client::k_usage;

namespace {

const char* k_exit_help =
    "Exit codes: 0 succeeded (or request done), 1 failed (job failed or request rejected),\n"
    "            2 cancelled, 3 usage or connection error.\n"
    "Server and token: --server/--token, else DEMLAB_SERVER/DEMLAB_TOKEN, else\n"
    "~/.config/demlab/config ('server = https://host:port', 'token = ...', 'cacert = FILE'),\n"
    "else http://127.0.0.1:8080 without a token.";

std::map<std::string, std::string> read_config_file() {
    std::map<std::string, std::string> out;
    const char* home = std::getenv("HOME");
    const char* xdg = std::getenv("XDG_CONFIG_HOME");
    std::string path = xdg ? std::string(xdg) + "/demlab/config"
                           : (home ? std::string(home) + "/.config/demlab/config" : "");
    if (path.empty()) return out;
    std::ifstream in(path);
    std::string line;
    while (std::getline(in, line)) {
        auto hash = line.find('#');
        if (hash != std::string::npos) line.erase(hash);
        auto eq = line.find('=');
        if (eq == std::string::npos) continue;
        auto trim = [](std::string s) {
            s.erase(0, s.find_first_not_of(" \t\""));
            s.erase(s.find_last_not_of(" \t\"\r") + 1);
            return s;
        };
        out[trim(line.substr(0, eq))] = trim(line.substr(eq + 1));
    }
    return out;
}

}  // namespace

int main(int argc, char** argv) {
    CLI::App app{"demlab - submit and follow DEM experiments on demlabd, or run one locally.",
                 "demlab"};
    app.footer(k_exit_help);
    app.set_version_flag("--version", std::string("demlab ") + demlab::code_version());
    app.require_subcommand(1);
    std::string server, token;
    app.add_option("--server", server, "demlabd URL (env DEMLAB_SERVER)");
    app.add_option("--token", token, "bearer token (env DEMLAB_TOKEN)");
    std::string cacert;
    app.add_option("--cacert", cacert,
                   "PEM file of the CA that signed an https:// server's certificate (env "
                   "DEMLAB_CACERT; default: the system's CAs)");

    demlab::client::JobCommands jobs;
    demlab::client::add_job_commands(app, jobs);
    demlab::client::RunCommand run;
    demlab::client::add_run_command(app, run);
    demlab::client::AnalyzeCommands analyze;
    demlab::client::add_analyze_commands(app, analyze);

    demlab::client::ExportOptions export_opts;
    auto* exportc = demlab::client::add_export_command(app, export_opts);

    demlab::client::ReproduceCommand reproduce;
    demlab::client::add_reproduce_command(app, reproduce);

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        if (auto hint = demlab::client::unknown_command_hint(app, argc, argv)) {
            std::cerr << *hint << "\n";
            return k_usage;
        }
        int rc = app.exit(e);
        return rc == 0 ? 0 : k_usage;
    }

    if (analyze.table2->parsed() || analyze.fold->parsed() || analyze.campaign->parsed() ||
        analyze.voids->parsed() || analyze.bands->parsed())
        return demlab::client::run_analyze(analyze);
    if (reproduce.app->parsed()) return demlab::client::run_reproduce(reproduce, argc, argv);

    auto cfg = read_config_file();
    if (server.empty() && std::getenv("DEMLAB_SERVER")) server = std::getenv("DEMLAB_SERVER");
    if (token.empty() && std::getenv("DEMLAB_TOKEN")) token = std::getenv("DEMLAB_TOKEN");
    if (server.empty()) server = cfg.count("server") ? cfg["server"] : "http://127.0.0.1:8080";
    if (token.empty() && cfg.count("token")) token = cfg["token"];
    if (cacert.empty() && !std::getenv("DEMLAB_CACERT") && cfg.count("cacert"))
        cacert = cfg["cacert"];
    if (!cacert.empty()) ::setenv("DEMLAB_CACERT", cacert.c_str(), 1);  // read by HttpClient

    try {
        if (run.app->parsed()) return demlab::client::run_run_command(run);
        if (exportc->parsed()) return demlab::client::run_export(export_opts, server, token);
        HttpClient http(server, token);
        if (auto rc = demlab::client::run_job_command(jobs, http)) return *rc;
    } catch (const ConnectionError& e) {
        std::cerr << "demlab: " << e.what() << "\n";
        return k_usage;
    } catch (const std::invalid_argument& e) {
        std::cerr << "demlab: " << e.what() << "\n";
        return k_usage;
    } catch (const std::exception& e) {
        std::cerr << "demlab: " << e.what() << "\n";
        return k_failed;
    }
    return k_usage;
}
