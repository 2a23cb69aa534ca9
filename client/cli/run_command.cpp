#include "cli/run_command.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/exit_codes.hpp"
#include "cli/fetch.hpp"
#include "cli/progress_bar.hpp"
#include "cli/read_text.hpp"
#include "job/run_files.hpp"
#include "job/spec_gateway.hpp"
#include "run/runner.hpp"

namespace demlab::client {

using nlohmann::json;

namespace {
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
    ProgressBar bar_;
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

void add_run_command(CLI::App& app, RunCommand& c) {
    c.app = app.add_subcommand("run", "run an experiment in this process (no server)");
    c.app->add_option("spec", c.spec_path, "SPEC.json")->required();
    c.app->add_option("-o,--output", c.out_path, "OUT.h5")->required();
    c.app->add_option("--threads", c.threads, "force-loop threads")->check(CLI::Range(1, 256));
    // What demlabd's Slurm executor passes (docs/cluster.md); useful by hand too.
    c.app->add_option("--checkpoint", c.files.checkpoint,
                      "checkpoint file (default OUT.h5.ckpt); a matching one is resumed from, "
                      "and SIGTERM writes one before exiting with status 2");
    c.app->add_flag("--no-resume", c.files.no_resume, "ignore an existing checkpoint");
    c.app->add_option("--assembly-cache", c.files.assembly_cache,
                      "directory of cached assemblies (shared with demlabd)");
    c.app->add_option("--progress-file", c.files.progress,
                      "rewrite this JSON file with the progress every half second");
    c.app->add_option("--result-file", c.files.result,
                      "write the outcome (summary, or error code and kind) here at the end");
    c.app->add_option("--max-steps", c.files.max_steps, "refuse longer runs (0 = no limit)")
        ->check(CLI::NonNegativeNumber);
    c.app
        ->add_option("--max-particles", c.files.max_particles,
                     "refuse larger assemblies (0 = no limit)")
        ->check(CLI::NonNegativeNumber);
}

int run_run_command(const RunCommand& c) {
    auto raw = json::parse(read_file(c.spec_path), nullptr, false);
    if (raw.is_discarded()) {
        std::cerr << "demlab: " << c.spec_path << " is not valid JSON\n";
        return k_usage;
    }
    auto gateway = demlab::job::make_spec_gateway();
    auto check = gateway->load_experiment(raw);
    if (!check.canonical) {
        for (const auto& p : check.problems) std::cerr << "demlab: " << problem_line(p) << "\n";
        return k_failed;
    }
    return run_locally(*check.canonical, c.out_path, c.threads, c.files);
}

}  // namespace demlab::client
