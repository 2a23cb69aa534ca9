#include "cli/job_commands.hpp"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <thread>
#include <vector>

#include "cli/exit_codes.hpp"
#include "cli/fetch.hpp"
#include "cli/progress_bar.hpp"
#include "cli/read_text.hpp"

namespace demlab::client {

using nlohmann::json;

namespace {

int exit_for_state(const std::string& s) {
    if (s == "succeeded") return k_ok;
    if (s == "cancelled") return k_cancelled;
    return k_failed;
}

/// Where a finished job's run ended (the catalog's strain of a succeeded job), if it says.
std::optional<double> final_strain_of(HttpClient& c, const std::string& id) {
    try {
        auto r = c.request("GET", "/v1/jobs/" + url_encode(id));
        auto j = json::parse(r.body, nullptr, false);
        if (r.status == 200 && j.is_object() && j["strain"].is_number())
            return j["strain"].get<double>();
    } catch (const std::exception&) {
        // Only the progress bar's last frame depends on it.
    }
    return std::nullopt;
}

/// Follows a job's event stream until its terminal state; reconnects with Last-Event-ID.
int wait_job(HttpClient& c, const std::string& id, bool quiet) {
    ProgressBar bar(isatty(STDERR_FILENO) && !quiet);
    std::string last_id;
    std::string final_state;
    for (int tries = 0; tries < 30 && final_state.empty(); ++tries) {
        try {
            c.stream_events("/v1/jobs/" + id + "/events", last_id, [&](const auto& ev) {
                last_id = ev.id;
                auto d = json::parse(ev.data, nullptr, false);
                if (!d.is_object()) return true;
                if (ev.type == "progress" && !quiet) {
                    bar.update(d.value("progress", 0.0), d.value("strain", 0.0),
                               d.value("eta_s", 0.0), d.value("stage", ""));
                } else if (ev.type == "state") {
                    std::string st = d.value("state", "");
                    if (!quiet && st == "succeeded") bar.done(final_strain_of(c, id));
                    if (!quiet) bar.line("job " + id + ": " + st);
                    if (st == "succeeded" || st == "failed" || st == "cancelled") {
                        final_state = st;
                        return false;
                    }
                }
                return true;
            });
        } catch (const ConnectionError&) {
            if (tries == 29) throw;
        }
        if (final_state.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(500));
    }
    if (final_state.empty()) {
        auto r = c.request("GET", "/v1/jobs/" + id);
        if (r.status != 200) return report_error(r);
        final_state = json::parse(r.body).value("state", "");
    }
    if (final_state == "failed") {
        auto r = c.request("GET", "/v1/jobs/" + id);
        auto j = json::parse(r.body, nullptr, false);
        if (j.is_object() && j["error"].is_object()) {
            std::cerr << "demlab: job " << id << " failed: " << j["error"].value("code", "") << ": "
                      << j["error"].value("message", "") << "\n";
        }
    }
    return exit_for_state(final_state);
}

void print_table(const json& items) {
    std::printf("%-22s %-10s %-8s %6s %5s %7s %6s %-8s %-20s %s\n", "ID", "STATE", "OWNER",
                "SERIES", "N", "GAMMA_O", "PROG", "ATTEMPTS", "CREATED", "LABEL");
    for (const auto& j : items) {
        const auto& idx = j["index"];
        auto s = [&](const char* k) {
            if (!idx.contains(k)) return std::string("-");
            return idx[k].is_string() ? idx[k].get<std::string>() : idx[k].dump();
        };
        // The label goes last: it is free text of any length.
        std::printf("%-22s %-10s %-8s %6s %5s %7s %5.0f%% %-8d %-20s %s\n",
                    j.value("id", "").c_str(), j.value("state", "").c_str(),
                    j.value("owner", "").c_str(), s("series").c_str(), s("n").c_str(),
                    s("gamma_o").c_str(), 100 * j.value("progress", 0.0), j.value("attempts", 0),
                    j.value("created_at", "").c_str(), idx.value("label", "").c_str());
    }
}

int submit(const JobCommands& c, HttpClient& http) {
    std::string body = c.spec_path == "-" ? read_stream(std::cin) : read_file(c.spec_path);
    std::map<std::string, std::string> h;
    if (!c.idempotency_key.empty()) h["Idempotency-Key"] = c.idempotency_key;
    std::string target = "/v1/jobs";
    std::string q;
    if (c.force) q += "force=true";
    if (c.priority != 0)
        q += (q.empty() ? "" : "&") + std::string("priority=") + std::to_string(c.priority);
    if (!q.empty()) target += "?" + q;
    auto r = http.request("POST", target, body, h);
    if (r.status != 202 && r.status != 200) return report_error(r);
    auto j = json::parse(r.body);
    std::vector<std::string> ids;
    if (j.contains("job_ids")) {
        std::cout << "campaign " << j.value("id", "") << "\n";
        for (const auto& x : j["job_ids"]) ids.push_back(x.get<std::string>());
    } else {
        ids.push_back(j.value("id", ""));
        if (r.status == 200 && !c.quiet) {
            std::cerr << "demlab: an identical experiment already succeeded (use --force "
                         "to rerun)\n";
        }
    }
    for (const auto& x : ids) std::cout << x << "\n";
    if (!c.wait_after_submit) return k_ok;
    int worst = k_ok;
    for (const auto& x : ids) worst = std::max(worst, wait_job(http, x, c.quiet));
    return worst;
}

int show_status(const JobCommands& c, HttpClient& http) {
    auto r = http.request("GET", "/v1/jobs/" + url_encode(c.id));
    if (r.status != 200) return report_error(r);
    auto j = json::parse(r.body);
    if (c.as_json) {
        std::cout << j.dump(2) << "\n";
    } else {
        std::printf("id        %s\nstate     %s\nowner     %s\nprogress  %.1f%%\n",
                    j.value("id", "").c_str(), j.value("state", "").c_str(),
                    j.value("owner", "").c_str(), 100 * j.value("progress", 0.0));
        if (!j["strain"].is_null()) std::printf("strain    %g\n", j["strain"].get<double>());
        if (!j["eta_s"].is_null()) std::printf("eta       %.0f s\n", j["eta_s"].get<double>());
        std::printf("attempts  %d\ncreated   %s\n", j.value("attempts", 0),
                    j.value("created_at", "").c_str());
        if (j["error"].is_object()) {
            std::printf("error     %s (%s): %s\n", j["error"].value("code", "").c_str(),
                        j["error"].value("kind", "").c_str(),
                        j["error"].value("message", "").c_str());
        }
    }
    return k_ok;
}

int list_jobs(const JobCommands& c, HttpClient& http) {
    std::string q = "limit=" + std::to_string(c.limit);
    for (const auto& [k, v] : c.filters) {
        if (!v.empty()) q += "&" + k + "=" + url_encode(v);
    }
    std::string cursor;
    json all_items = json::array();
    do {
        auto r = http.request("GET", "/v1/jobs?" + q + (cursor.empty() ? "" : "&cursor=" + cursor));
        if (r.status != 200) return report_error(r);
        auto j = json::parse(r.body);
        for (auto& it : j["items"]) all_items.push_back(it);
        cursor = j["next_cursor"].is_string() ? j["next_cursor"].get<std::string>() : "";
    } while (c.all && !cursor.empty());
    if (c.as_json) {
        for (const auto& it : all_items) std::cout << it.dump() << "\n";
    } else {
        print_table(all_items);
        if (!cursor.empty()) std::cerr << "(more: use --all or a larger --limit)\n";
    }
    return k_ok;
}

int cancel_job(const JobCommands& c, HttpClient& http) {
    auto r = http.request("DELETE", "/v1/jobs/" + url_encode(c.id));
    if (r.status != 200 && r.status != 202) return report_error(r);
    std::cout << c.id << " " << json::parse(r.body).value("state", "") << "\n";
    return k_ok;
}

int show_result(const JobCommands& c, HttpClient& http) {
    auto r = http.request("GET", "/v1/results/" + url_encode(c.id));
    if (r.status != 200) return report_error(r);
    std::cout << json::parse(r.body).dump(2) << "\n";
    return k_ok;
}

int print_dataset(const JobCommands& c, HttpClient& http) {
    std::string q;
    if (!c.rows.empty()) q += "rows=" + url_encode(c.rows);
    if (!c.cols.empty()) q += (q.empty() ? "" : "&") + std::string("cols=") + url_encode(c.cols);
    if (c.csv) q += (q.empty() ? "" : "&") + std::string("format=csv");
    // h5py's absolute form ("/timeseries/sigma21") names the same dataset.
    std::string path = c.dataset;
    path.erase(0, std::min(path.find_first_not_of('/'), path.size()));
    auto r = http.request(
        "GET", "/v1/results/" + url_encode(c.id) + "/data/" + path + (q.empty() ? "" : "?" + q));
    if (r.status != 200) return report_error(r);
    std::cout << r.body;
    if (!c.csv) std::cout << "\n";
    return k_ok;
}

int rotate_token(HttpClient& http) {
    auto r = http.request("POST", "/v1/tokens/rotate");
    if (r.status != 200) return report_error(r);
    const auto j = json::parse(r.body);
    std::cout << j.value("token", "") << "\n";
    std::cerr << "demlab: new token for '" << j.value("user", "") << "'"
              << (j["expires_at"].is_string() ? ", expires " + j["expires_at"].get<std::string>()
                                              : std::string())
              << "; the old one no longer works: put the new one in DEMLAB_TOKEN or "
                 "~/.config/demlab/config (token = ...)\n";
    return k_ok;
}

}  // namespace

void add_job_commands(CLI::App& app, JobCommands& c) {
    c.submit = app.add_subcommand("submit", "submit an experiment or campaign JSON file");
    c.submit->add_option("spec", c.spec_path, "SPEC.json, or - for standard input")->required();
    c.submit->add_flag("--wait", c.wait_after_submit, "wait for the job(s) to finish");
    c.submit->add_flag("--force", c.force, "run even if an identical spec already succeeded");
    c.submit->add_option("--priority", c.priority, "-10..10")->check(CLI::Range(-10, 10));
    c.submit->add_option("--idempotency-key", c.idempotency_key,
                         "makes retries of this submission safe");
    c.submit->add_flag("-q,--quiet", c.quiet, "no progress output");

    c.status = app.add_subcommand("status", "show a job");
    c.status->add_option("id", c.id)->required();
    c.status->add_flag("--json", c.as_json, "print the raw JSON");

    c.wait = app.add_subcommand("wait", "follow a job to its end (progress bar, ETA)");
    c.wait->add_option("id", c.id)->required();
    c.wait->add_flag("-q,--quiet", c.quiet, "no progress output");

    c.list = app.add_subcommand("list", "list jobs");
    for (const char* f : {"state", "owner", "series", "n", "phi", "gamma_o", "condition",
                          "campaign", "label", "created_after", "created_before", "sort"}) {
        c.list->add_option(std::string("--") + f, c.filters[f], std::string("filter: ") + f);
    }
    c.list->add_option("--limit", c.limit, "rows per page (1..1000)")->check(CLI::Range(1, 1000));
    c.list->add_flag("--all", c.all, "follow cursors to the end");
    c.list->add_flag("--json", c.as_json, "print JSON lines");

    c.cancel = app.add_subcommand("cancel", "cancel a job");
    c.cancel->add_option("id", c.id)->required();

    c.get = app.add_subcommand("get", "show a job's result summary");
    c.get->add_option("id", c.id)->required();

    c.data = app.add_subcommand("data", "print a dataset (or slice) of a result");
    c.data->add_option("id", c.id)->required();
    c.data->add_option("dataset", c.dataset, "e.g. /profiles/sigma21 (leading / optional)")
        ->required();
    c.data->add_option("--rows", c.rows, "a:b (half-open)");
    c.data->add_option("--cols", c.cols, "c:d (half-open)");
    c.data->add_flag("--csv", c.csv, "CSV with a 'name [units]' header row instead of JSON");

    auto* token_cmd = app.add_subcommand("token", "manage your own bearer token");
    token_cmd->require_subcommand(1);
    c.rotate = token_cmd->add_subcommand(
        "rotate", "replace your token by a new one (printed once; the old one stops working)");

    c.fetch = app.add_subcommand("fetch", "download a result payload (SHA-256 verified)");
    c.fetch->add_option("id", c.id)->required();
    c.fetch->add_option("-o,--output", c.out_path, "FILE.h5")->required();
}

std::optional<int> run_job_command(const JobCommands& c, HttpClient& http) {
    if (c.submit->parsed()) return submit(c, http);
    if (c.wait->parsed()) return wait_job(http, c.id, c.quiet);
    if (c.status->parsed()) return show_status(c, http);
    if (c.list->parsed()) return list_jobs(c, http);
    if (c.cancel->parsed()) return cancel_job(c, http);
    if (c.get->parsed()) return show_result(c, http);
    if (c.data->parsed()) return print_dataset(c, http);
    if (c.fetch->parsed()) return fetch_payload(http, c.id, c.out_path);
    if (c.rotate->parsed()) return rotate_token(http);
    return std::nullopt;
}

}  // namespace demlab::client
