#include "reproduce/pool.hpp"

#include <condition_variable>
#include <mutex>
#include <optional>
#include <thread>

#include "run/runner.hpp"
#include "spec/canonical.hpp"
#include "store/payload_reader.hpp"

namespace demlab::reproduce {

namespace {

class SilentControl final : public run::Control {
  public:
    void on_progress(const run::Progress&) override {}
    bool cancel_requested() const override { return false; }
};

// A complete payload of this very spec, as a run would have left it; nothing otherwise (absent,
// partial, unreadable, or another spec).
std::optional<JobOutcome> read_back(const Job& job, const std::filesystem::path& payload) {
    std::error_code ec;
    if (!std::filesystem::exists(payload, ec)) return std::nullopt;
    try {
        const auto r = store::PayloadReader::open(payload);
        if (!r.complete() || r.string_attribute("/", "spec_hash") != spec::spec_hash(job.spec))
            return std::nullopt;
        const auto summary = nlohmann::json::parse(r.string_attribute("/", "summary"));
        JobOutcome out;
        out.payload = payload;
        out.ok = true;
        out.reused = true;
        out.wall_time_s = summary.at("wall_time_s").get<double>();
        out.steps = summary.at("steps").get<std::int64_t>();
        out.steps_run = summary.value("steps_this_attempt", out.steps);
        return out;
    } catch (const std::exception&) {
        return std::nullopt;
    }
}

JobOutcome run_one(const Job& job, const PoolOptions& options) {
    JobOutcome out;
    out.payload = options.payload_dir / (job.name + ".h5");
    if (options.reuse_payloads)
        if (auto reused = read_back(job, out.payload)) return *reused;
    run::Options o;
    o.payload = out.payload;
    o.assembly_cache = options.assembly_cache;
    o.threads = 1;
    o.resume = false;  // a reproduction starts from scratch: stale checkpoints are not trusted
    SilentControl control;
    try {
        const run::Result r = run::execute(job.spec, o, control);
        out.ok = true;
        out.wall_time_s = r.wall_time_s;
        out.steps = r.summary.value("steps", r.steps);  // the experiment's own steps
        out.steps_run = r.summary.value("steps_this_attempt", out.steps);
    } catch (const run::RunError& e) {
        out.error = e.code() + ": " + e.what();
    } catch (const std::exception& e) {
        out.error = e.what();
    }
    return out;
}

}  // namespace

std::vector<JobOutcome> run_jobs(const Plan& plan, const PoolOptions& options) {
    const std::size_t n = plan.jobs.size();
    std::vector<JobOutcome> outcomes(n);
    std::vector<char> started(n, 0), ended(n, 0);
    std::size_t done = 0;
    std::mutex m;
    std::condition_variable cv;

    // The first job, in plan order, that has not started and whose prerequisite has ended.
    auto next_ready = [&]() -> std::ptrdiff_t {
        for (std::size_t i = 0; i < n; ++i) {
            const int after = plan.jobs[i].after;
            if (!started[i] && (after < 0 || ended[static_cast<std::size_t>(after)]))
                return static_cast<std::ptrdiff_t>(i);
        }
        return -1;
    };
    auto worker = [&] {
        std::unique_lock lock(m);
        for (;;) {
            std::ptrdiff_t i = -1;
            cv.wait(lock, [&] { return done == n || (i = next_ready()) >= 0; });
            if (i < 0) return;
            const auto k = static_cast<std::size_t>(i);
            started[k] = 1;
            lock.unlock();
            JobOutcome r = run_one(plan.jobs[k], options);
            lock.lock();
            outcomes[k] = std::move(r);
            ended[k] = 1;
            ++done;
            if (options.on_done) options.on_done(k, plan.jobs[k], outcomes[k], done);
            cv.notify_all();
        }
    };
    const int workers = std::max(1, options.workers);
    std::vector<std::jthread> threads;
    for (int w = 0; w < workers; ++w) threads.emplace_back(worker);
    threads.clear();  // joins
    return outcomes;
}

}  // namespace demlab::reproduce
