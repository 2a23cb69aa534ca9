#pragma once
// The commands that talk to demlabd about jobs: submit, status, wait, list, cancel, get, data,
// fetch and token rotate. Only their options and their requests live here.
#include <CLI/CLI.hpp>
#include <map>
#include <optional>
#include <string>

#include "cli/http_client.hpp"

namespace demlab::client {

struct JobCommands {
    CLI::App *submit = nullptr, *status = nullptr, *wait = nullptr, *list = nullptr,
             *cancel = nullptr, *get = nullptr, *data = nullptr, *fetch = nullptr,
             *rotate = nullptr;
    std::string spec_path, id, dataset, out_path, rows, cols, idempotency_key;
    bool wait_after_submit = false, force = false, as_json = false, csv = false, quiet = false,
         all = false;
    int priority = 0, limit = 50;
    std::map<std::string, std::string> filters;  ///< list's, by query parameter
};

/// Adds the commands to `app`; their options are bound to `c`, which must outlive the parse.
void add_job_commands(CLI::App& app, JobCommands& c);
/// The exit code of whichever of these commands was parsed; nothing when none was.
std::optional<int> run_job_command(const JobCommands& c, HttpClient& http);

}  // namespace demlab::client
