#include "jobs/job_runner.hpp"

#include <chrono>
#include <csignal>
#include <fstream>
#include <span>
#include <stdexcept>
#include <thread>

#include "store/atomic_file.hpp"

namespace demlab::server::jobs {

namespace {

class RealRunner final : public JobRunner {
  public:
    run::Result execute(const nlohmann::json& spec, const run::Options& options,
                        run::Control& control) override {
        return run::execute(spec, options, control);
    }
    std::string name() const override { return "demlab::run::execute"; }
};

class FakeRunner final : public JobRunner {
  public:
    explicit FakeRunner(FakeRunnerOptions o) : o_(o) {}

    run::Result execute(const nlohmann::json& spec, const run::Options& options,
                        run::Control& control) override {
        auto t0 = std::chrono::steady_clock::now();
        const std::filesystem::path ckpt = run::checkpoint_path(options);
        std::string key = spec.dump();
        int start = 0;
        if (options.resume) {
            std::ifstream in(ckpt);
            std::string saved_key;
            int saved_step = 0;
            if (in >> saved_step && in.ignore() && std::getline(in, saved_key) &&
                saved_key == key) {
                start = saved_step;
            }
        }
        auto save = [&](int step) {
            std::ofstream out(ckpt, std::ios::trunc);
            out << step << '\n' << key << '\n';
        };
        for (int step = start; step < o_.steps; ++step) {
            if (control.cancel_requested()) {
                save(step);
                throw run::Cancelled();
            }
            std::this_thread::sleep_for(std::chrono::milliseconds(o_.step_ms));
            if (step == 2 && !o_.fault_label.empty() && spec.value("label", "") == o_.fault_label)
                std::raise(SIGSEGV);
            run::Progress p;
            p.step = step + 1;
            p.planned_steps = o_.steps;
            p.fraction = double(step + 1) / o_.steps;
            p.strain = 0.002 * p.fraction;
            p.eta_s = (o_.steps - step - 1) * o_.step_ms / 1000.0;
            p.particle_steps_per_s = 64.0 * 1000.0 / std::max(1, o_.step_ms);
            p.stage = "shear";
            p.gamma = p.strain;
            p.sigma21 = 0.5 * p.fraction;  // a made-up curve the dashboard can draw live
            control.on_progress(p);
            // Periodic checkpoints, like the real runner: a crash resumes from here.
            if ((step + 1) % 5 == 0) save(step + 1);
        }
        // Durable before it returns, like the real runner's finalize(): the worker then
        // commits the success, and a power loss after that commit must find the payload.
        const std::string payload =
            "demlab fake payload\n" + key + '\n' + std::to_string(o_.steps) + '\n';
        store::write_file_atomically(options.payload, std::as_bytes(std::span(payload)));
        std::error_code ec;
        std::filesystem::remove(ckpt, ec);
        run::Result r;
        r.payload = options.payload;
        r.steps = o_.steps;
        r.wall_time_s =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        r.summary = {{"runner", "fake"}, {"steps", o_.steps}, {"resumed_from_step", start}};
        return r;
    }
    std::string name() const override { return "fake"; }

  private:
    FakeRunnerOptions o_;
};

}  // namespace

std::unique_ptr<JobRunner> make_real_runner() { return std::make_unique<RealRunner>(); }

std::unique_ptr<JobRunner> make_fake_runner(FakeRunnerOptions options) {
    return std::make_unique<FakeRunner>(options);
}

}  // namespace demlab::server::jobs
