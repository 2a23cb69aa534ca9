// demlab: command-line client of demlabd, plus `demlab run` (in-process, no server).
#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>
#include <thread>

#include "cli/analyze.hpp"
#include "cli/export_command.hpp"
#include "cli/fetch.hpp"
#include "cli/http_client.hpp"
#include "cli/reproduce_command.hpp"
#include "cli/suggest.hpp"
#include "job/run_files.hpp"
#include "job/spec_gateway.hpp"
#include "run/runner.hpp"
#include "version/code_version.hpp"

using demlab::client::ConnectionError;
using demlab::client::HttpClient;
using demlab::client::HttpResult;
using demlab::client::report_error;
using demlab::client::url_encode;
using nlohmann::json;

namespace {

constexpr int k_ok = 0, k_failed = 1, k_cancelled = 2, k_usage = 3;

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

int exit_for_state(const std::string& s) {
    if (s == "succeeded") return k_ok;
    if (s == "cancelled") return k_cancelled;
    return k_failed;
}

std::string read_stream(std::istream& in) {
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

std::string read_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw std::invalid_argument("cannot read '" + path + "'");
    return read_stream(in);
}

class Progress {
  public:
    explicit Progress(bool tty) : tty_(tty) {}
    void update(double frac, double strain, double eta, const std::string& stage) {
        if (tty_) {
            int width = 30, filled = static_cast<int>(frac * width + 0.5);
            // \x1b[K clears what a longer previous frame (another stage's name) left behind.
            std::fprintf(stderr, "\r[%s%s] %5.1f%%  strain %.5f  ETA %s  %s\x1b[K",
                         std::string(static_cast<std::size_t>(filled), '#').c_str(),
                         std::string(static_cast<std::size_t>(width - filled), '-').c_str(),
                         100 * frac, strain, fmt_eta(eta).c_str(), stage.c_str());
            std::fflush(stderr);
            dirty_ = true;
            last_strain_ = strain;
        } else if (frac >= next_report_ || frac >= 1.0) {
            std::fprintf(stderr, "progress %5.1f%% strain %.5f ETA %s\n", 100 * frac, strain,
                         fmt_eta(eta).c_str());
            next_report_ = frac + 0.1;
        }
    }
    /// The last frame of a run that ended well: 100 %, its final strain, no stage left over.
    void done(std::optional<double> final_strain) {
        if (!tty_) return;
        update(1.0, final_strain.value_or(last_strain_), 0, "done");
    }
    void line(const std::string& s) {
        if (dirty_) std::fprintf(stderr, "\n");
        dirty_ = false;
        std::fprintf(stderr, "%s\n", s.c_str());
    }
    ~Progress() {
        if (dirty_) std::fprintf(stderr, "\n");
    }

  private:
    static std::string fmt_eta(double s) {
        if (s <= 0) return "-";
        char buf[32];
        if (s < 120) {
            std::snprintf(buf, sizeof buf, "%.0fs", s);
        } else {
            std::snprintf(buf, sizeof buf, "%dm%02ds", int(s) / 60, int(s) % 60);
        }
        return buf;
    }
    bool tty_;
    bool dirty_ = false;
    double last_strain_ = 0;
    double next_report_ = 0;
};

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
    Progress bar(isatty(STDERR_FILENO) && !quiet);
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

struct RunFiles {
    std::string checkpoint, assembly_cache, progress, result;
    bool no_resume = false;
    std::int64_t max_steps = 0, max_particles = 0;
};

// Set by SIGTERM (scancel, a Slurm time limit, a shutdown): the run checkpoints and stops.
volatile std::sig_atomic_t g_terminate = 0;
extern "C" void on_terminate(int) { g_terminate = 1; }

class CliControl final : public demlab::run::Control {
  public:
    CliControl(bool tty, std::string progress_file)
        : bar_(tty), progress_file_(std::move(progress_file)) {}
    void on_progress(const demlab::run::Progress& p) override {
        bar_.update(p.fraction, p.strain, p.eta_s, p.stage);
        if (progress_file_.empty()) return;
        auto now = std::chrono::steady_clock::now();
        if (p.fraction < 1.0 && now - last_write_ < std::chrono::milliseconds(500)) return;
        last_write_ = now;
        try {
            demlab::job::write_text_atomically(progress_file_,
                                               demlab::job::progress_to_json(p).dump(), false);
        } catch (const std::exception&) {
            // Progress is advisory: a full or flaky shared disk must not fail the run.
        }
    }
    bool cancel_requested() const override { return g_terminate != 0; }
    void on_notice(const std::string& message) override {
        // On a cluster node this lands in the job's Slurm output (attempt-<n>.out).
        bar_.line("demlab: notice: " + message);
    }

  private:
    Progress bar_;
    std::string progress_file_;
    std::chrono::steady_clock::time_point last_write_{};
};

int run_locally(const json& canonical, const std::string& out_path, int threads,
                const RunFiles& f) {
    namespace job = demlab::job;
    struct sigaction sa {};
    sa.sa_handler = on_terminate;
    sigemptyset(&sa.sa_mask);
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    auto write_result = [&](const json& r) {
        if (f.result.empty()) return;
        try {
            job::write_text_atomically(f.result, r.dump(), true);
        } catch (const std::exception& e) {
            std::cerr << "demlab: " << e.what() << "\n";
        }
    };
    demlab::run::Options opt;
    opt.payload = out_path;
    opt.checkpoint = f.checkpoint;
    opt.assembly_cache = f.assembly_cache;
    opt.threads = threads;
    opt.resume = !f.no_resume;
    opt.max_steps = f.max_steps;
    opt.max_particles = f.max_particles;
    CliControl ctl(isatty(STDERR_FILENO), f.progress);
    try {
        auto res = demlab::run::execute(canonical, opt, ctl);
        write_result(job::result_succeeded(res));
        std::cerr << "demlab: wrote " << res.payload.string() << " (" << res.steps << " steps, "
                  << res.wall_time_s << " s)\n";
        std::cout << res.summary.dump(2) << "\n";
        return k_ok;
    } catch (const demlab::run::RunError& e) {
        bool system = e.kind() == demlab::run::ErrorKind::system;
        write_result(job::result_failed(e.code(), system ? "system" : "user", e.what()));
        std::cerr << "demlab: run failed: " << e.code() << ": " << e.what() << "\n";
        return k_failed;
    } catch (const demlab::run::Cancelled&) {
        write_result(job::result_interrupted());
        std::cerr << "demlab: interrupted; checkpoint written, rerun to resume\n";
        return k_cancelled;
    } catch (const std::exception& e) {
        write_result(job::result_failed("demlab.system.002", "system", e.what()));
        std::cerr << "demlab: run failed: " << e.what() << "\n";
        return k_failed;
    }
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

    std::string spec_path, id, dataset, out_path, rows, cols, idem;
    bool wait = false, force = false, as_json = false, csv = false, quiet = false, all = false;
    int priority = 0, limit = 50;
    std::map<std::string, std::string> filters;

    auto* submit = app.add_subcommand("submit", "submit an experiment or campaign JSON file");
    submit->add_option("spec", spec_path, "SPEC.json, or - for standard input")->required();
    submit->add_flag("--wait", wait, "wait for the job(s) to finish");
    submit->add_flag("--force", force, "run even if an identical spec already succeeded");
    submit->add_option("--priority", priority, "-10..10")->check(CLI::Range(-10, 10));
    submit->add_option("--idempotency-key", idem, "makes retries of this submission safe");
    submit->add_flag("-q,--quiet", quiet, "no progress output");

    auto* status = app.add_subcommand("status", "show a job");
    status->add_option("id", id)->required();
    status->add_flag("--json", as_json, "print the raw JSON");

    auto* waitc = app.add_subcommand("wait", "follow a job to its end (progress bar, ETA)");
    waitc->add_option("id", id)->required();
    waitc->add_flag("-q,--quiet", quiet, "no progress output");

    auto* list = app.add_subcommand("list", "list jobs");
    for (const char* f : {"state", "owner", "series", "n", "phi", "gamma_o", "condition",
                          "campaign", "label", "created_after", "created_before", "sort"}) {
        list->add_option(std::string("--") + f, filters[f], std::string("filter: ") + f);
    }
    list->add_option("--limit", limit, "rows per page (1..1000)")->check(CLI::Range(1, 1000));
    list->add_flag("--all", all, "follow cursors to the end");
    list->add_flag("--json", as_json, "print JSON lines");

    auto* cancel = app.add_subcommand("cancel", "cancel a job");
    cancel->add_option("id", id)->required();

    auto* get = app.add_subcommand("get", "show a job's result summary");
    get->add_option("id", id)->required();

    auto* data = app.add_subcommand("data", "print a dataset (or slice) of a result");
    data->add_option("id", id)->required();
    data->add_option("dataset", dataset, "e.g. /profiles/sigma21 (leading / optional)")->required();
    data->add_option("--rows", rows, "a:b (half-open)");
    data->add_option("--cols", cols, "c:d (half-open)");
    data->add_flag("--csv", csv, "CSV with a 'name [units]' header row instead of JSON");

    auto* token_cmd = app.add_subcommand("token", "manage your own bearer token");
    token_cmd->require_subcommand(1);
    auto* rotate = token_cmd->add_subcommand(
        "rotate", "replace your token by a new one (printed once; the old one stops working)");

    auto* fetch = app.add_subcommand("fetch", "download a result payload (SHA-256 verified)");
    fetch->add_option("id", id)->required();
    fetch->add_option("-o,--output", out_path, "FILE.h5")->required();

    auto* runc = app.add_subcommand("run", "run an experiment in this process (no server)");
    runc->add_option("spec", spec_path, "SPEC.json")->required();
    runc->add_option("-o,--output", out_path, "OUT.h5")->required();
    int threads = 1;
    runc->add_option("--threads", threads, "force-loop threads")->check(CLI::Range(1, 256));
    // What demlabd's Slurm executor passes (docs/cluster.md); useful by hand too.
    RunFiles run_files;
    runc->add_option("--checkpoint", run_files.checkpoint,
                     "checkpoint file (default OUT.h5.ckpt); a matching one is resumed from, "
                     "and SIGTERM writes one before exiting with status 2");
    runc->add_flag("--no-resume", run_files.no_resume, "ignore an existing checkpoint");
    runc->add_option("--assembly-cache", run_files.assembly_cache,
                     "directory of cached assemblies (shared with demlabd)");
    runc->add_option("--progress-file", run_files.progress,
                     "rewrite this JSON file with the progress every half second");
    runc->add_option("--result-file", run_files.result,
                     "write the outcome (summary, or error code and kind) here at the end");
    runc->add_option("--max-steps", run_files.max_steps, "refuse longer runs (0 = no limit)")
        ->check(CLI::NonNegativeNumber);
    runc->add_option("--max-particles", run_files.max_particles,
                     "refuse larger assemblies (0 = no limit)")
        ->check(CLI::NonNegativeNumber);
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
        if (runc->parsed()) {
            auto raw = json::parse(read_file(spec_path), nullptr, false);
            if (raw.is_discarded()) {
                std::cerr << "demlab: " << spec_path << " is not valid JSON\n";
                return k_usage;
            }
            auto gateway = demlab::job::make_spec_gateway();
            auto check = gateway->load_experiment(raw);
            if (!check.canonical) {
                for (const auto& p : check.problems)
                    std::cerr << "demlab: " << demlab::client::problem_line(p) << "\n";
                return k_failed;
            }
            return run_locally(*check.canonical, out_path, threads, run_files);
        }

        if (exportc->parsed()) return demlab::client::run_export(export_opts, server, token);

        HttpClient c(server, token);
        if (submit->parsed()) {
            std::string body = spec_path == "-" ? read_stream(std::cin) : read_file(spec_path);
            std::map<std::string, std::string> h;
            if (!idem.empty()) h["Idempotency-Key"] = idem;
            std::string target = "/v1/jobs";
            std::string q;
            if (force) q += "force=true";
            if (priority != 0)
                q += (q.empty() ? "" : "&") + std::string("priority=") + std::to_string(priority);
            if (!q.empty()) target += "?" + q;
            auto r = c.request("POST", target, body, h);
            if (r.status != 202 && r.status != 200) return report_error(r);
            auto j = json::parse(r.body);
            std::vector<std::string> ids;
            if (j.contains("job_ids")) {
                std::cout << "campaign " << j.value("id", "") << "\n";
                for (const auto& x : j["job_ids"]) ids.push_back(x.get<std::string>());
            } else {
                ids.push_back(j.value("id", ""));
                if (r.status == 200 && !quiet) {
                    std::cerr << "demlab: an identical experiment already succeeded (use --force "
                                 "to rerun)\n";
                }
            }
            for (const auto& x : ids) std::cout << x << "\n";
            if (!wait) return k_ok;
            int worst = k_ok;
            for (const auto& x : ids) worst = std::max(worst, wait_job(c, x, quiet));
            return worst;
        }
        if (waitc->parsed()) return wait_job(c, id, quiet);
        if (status->parsed()) {
            auto r = c.request("GET", "/v1/jobs/" + url_encode(id));
            if (r.status != 200) return report_error(r);
            auto j = json::parse(r.body);
            if (as_json) {
                std::cout << j.dump(2) << "\n";
            } else {
                std::printf("id        %s\nstate     %s\nowner     %s\nprogress  %.1f%%\n",
                            j.value("id", "").c_str(), j.value("state", "").c_str(),
                            j.value("owner", "").c_str(), 100 * j.value("progress", 0.0));
                if (!j["strain"].is_null())
                    std::printf("strain    %g\n", j["strain"].get<double>());
                if (!j["eta_s"].is_null())
                    std::printf("eta       %.0f s\n", j["eta_s"].get<double>());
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
        if (list->parsed()) {
            std::string q = "limit=" + std::to_string(limit);
            for (const auto& [k, v] : filters) {
                if (!v.empty()) q += "&" + k + "=" + url_encode(v);
            }
            std::string cursor;
            json all_items = json::array();
            do {
                auto r =
                    c.request("GET", "/v1/jobs?" + q + (cursor.empty() ? "" : "&cursor=" + cursor));
                if (r.status != 200) return report_error(r);
                auto j = json::parse(r.body);
                for (auto& it : j["items"]) all_items.push_back(it);
                cursor = j["next_cursor"].is_string() ? j["next_cursor"].get<std::string>() : "";
            } while (all && !cursor.empty());
            if (as_json) {
                for (const auto& it : all_items) std::cout << it.dump() << "\n";
            } else {
                print_table(all_items);
                if (!cursor.empty()) std::cerr << "(more: use --all or a larger --limit)\n";
            }
            return k_ok;
        }
        if (cancel->parsed()) {
            auto r = c.request("DELETE", "/v1/jobs/" + url_encode(id));
            if (r.status != 200 && r.status != 202) return report_error(r);
            std::cout << id << " " << json::parse(r.body).value("state", "") << "\n";
            return k_ok;
        }
        if (get->parsed()) {
            auto r = c.request("GET", "/v1/results/" + url_encode(id));
            if (r.status != 200) return report_error(r);
            std::cout << json::parse(r.body).dump(2) << "\n";
            return k_ok;
        }
        if (data->parsed()) {
            std::string q;
            if (!rows.empty()) q += "rows=" + url_encode(rows);
            if (!cols.empty())
                q += (q.empty() ? "" : "&") + std::string("cols=") + url_encode(cols);
            if (csv) q += (q.empty() ? "" : "&") + std::string("format=csv");
            // h5py's absolute form ("/timeseries/sigma21") names the same dataset.
            dataset.erase(0, std::min(dataset.find_first_not_of('/'), dataset.size()));
            auto r = c.request("GET", "/v1/results/" + url_encode(id) + "/data/" + dataset +
                                          (q.empty() ? "" : "?" + q));
            if (r.status != 200) return report_error(r);
            std::cout << r.body;
            if (!csv) std::cout << "\n";
            return k_ok;
        }
        if (fetch->parsed()) return demlab::client::fetch_payload(c, id, out_path);
        if (rotate->parsed()) {
            auto r = c.request("POST", "/v1/tokens/rotate");
            if (r.status != 200) return report_error(r);
            const auto j = json::parse(r.body);
            std::cout << j.value("token", "") << "\n";
            std::cerr << "demlab: new token for '" << j.value("user", "") << "'"
                      << (j["expires_at"].is_string()
                              ? ", expires " + j["expires_at"].get<std::string>()
                              : std::string())
                      << "; the old one no longer works: put the new one in DEMLAB_TOKEN or "
                         "~/.config/demlab/config (token = ...)\n";
            return k_ok;
        }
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
