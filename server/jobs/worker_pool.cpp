#include "jobs/worker_pool.hpp"

#include <chrono>
#include <cstdio>

#include "common/log.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "jobs/cache_hygiene.hpp"
#include "jobs/crash_record.hpp"
#include "jobs/progress_row.hpp"
#include "spec/codes.hpp"
#include "store/atomic_file.hpp"
#include "store/payload_writer.hpp"

namespace demlab::server::jobs {

using Clock = std::chrono::steady_clock;

struct WorkerPool::Running {
    std::string job_id;
    int attempt = 0;
    std::atomic<bool> cancel{false};
    std::atomic<bool> drain{false};
    std::atomic<bool> wall_exceeded{false};
    Clock::time_point started = Clock::now();
    std::atomic<double> pss{0};
};

class WorkerPool::Control final : public run::Control {
  public:
    Control(WorkerPool& pool, std::shared_ptr<Running> r) : pool_(pool), r_(std::move(r)) {}

    void on_progress(const run::Progress& p) override {
        r_->pss = p.particle_steps_per_s;
        auto now = Clock::now();
        // Throttle: the catalog row and the event log get at most one write per interval, plus
        // the final 100 % report.
        bool last = p.fraction >= 1.0;
        if (!last &&
            now - last_write_ < std::chrono::milliseconds(pool_.options_.progress_event_ms)) {
            return;
        }
        last_write_ = now;
        pool_.catalog_.post_progress(r_->job_id, r_->attempt, progress_row(p), true);
    }
    bool cancel_requested() const override {
        return r_->cancel.load() || r_->drain.load() || r_->wall_exceeded.load();
    }
    void on_notice(const std::string& message) override {
        log::warn("job.notice", message, r_->job_id);
    }

  private:
    WorkerPool& pool_;
    std::shared_ptr<Running> r_;
    Clock::time_point last_write_{};
};

WorkerPool::WorkerPool(catalog::Catalog& catalog, JobRunner& runner, metrics::Registry& metrics,
                       WorkerOptions options)
    : catalog_(catalog), runner_(runner), metrics_(metrics), options_(std::move(options)) {
    store::create_directories_durably(options_.data_dir / "payloads");
    store::create_directories_durably(options_.data_dir / "checkpoints");
}

WorkerPool::~WorkerPool() {
    drain();
    join();
}

void WorkerPool::start() {
    for (int i = 0; i < options_.workers; ++i) threads_.emplace_back([this, i] { worker_loop(i); });
    monitor_ = std::thread([this] { monitor_loop(); });
}

void WorkerPool::notify_new_work() {
    {
        std::lock_guard lk(mu_);
        ++wake_;
    }
    cv_.notify_all();
}

void WorkerPool::cancel(const std::string& job_id) {
    std::lock_guard lk(mu_);
    auto it = running_.find(job_id);
    if (it != running_.end()) it->second->cancel = true;
}

int WorkerPool::busy_workers() const {
    std::lock_guard lk(mu_);
    return static_cast<int>(running_.size());
}

void WorkerPool::drain() {
    std::lock_guard lk(mu_);
    stop_ = true;
    for (auto& [id, r] : running_) r->drain = true;
    cv_.notify_all();
}

void WorkerPool::join() {
    for (auto& t : threads_) {
        if (t.joinable()) t.join();
    }
    threads_.clear();
    if (monitor_.joinable()) monitor_.join();
}

void WorkerPool::worker_loop(int /*index*/) {
    for (;;) {
        std::uint64_t seen;
        {
            std::lock_guard lk(mu_);
            if (stop_) return;
            seen = wake_;
        }
        std::optional<catalog::Claim> claim;
        try {
            claim = claim_within_caps();
        } catch (const std::exception& e) {
            log::error("job.claim_failed", e.what(), {}, spec::codes::internal_error);
        }
        if (claim) {
            const std::string job_id = claim->job.id;
            try {
                run_one(std::move(*claim));
            } catch (const std::exception& e) {
                // The attempt's end could not be committed (a full or failing disk): it stays
                // running in the catalog, and the next boot requeues it as lost. Escaping this
                // thread would abort the daemon and charge the job with a worker fault.
                log::error("job.commit_failed",
                           std::string("the attempt's end was not recorded: ") + e.what(), job_id,
                           spec::codes::io_error);
            }
            continue;
        }
        std::unique_lock lk(mu_);
        // Poll every second as a fallback to notifications (e.g. work requeued by retry).
        cv_.wait_for(lk, std::chrono::seconds(1), [&] { return stop_ || wake_ != seen; });
    }
}

std::optional<catalog::Claim> WorkerPool::claim_within_caps() {
    std::lock_guard claiming(claim_mu_);
    std::set<std::string> at_cap;
    {
        std::lock_guard lk(mu_);
        if (options_.max_running_per_user > 0)
            for (const auto& [owner, n] : running_per_owner_)
                if (n >= options_.max_running_per_user) at_cap.insert(owner);
    }
    auto claim = catalog_.claim_next(options_.boot_id, options_.lease_ms, at_cap);
    if (claim) {
        std::lock_guard lk(mu_);
        ++running_per_owner_[claim->job.owner];
    }
    return claim;
}

run::Options WorkerPool::attempt_options(const catalog::Claim& claim) const {
    run::Options opt;
    opt.payload = options_.data_dir / "payloads" / (claim.job.id + ".h5");
    opt.checkpoint = options_.data_dir / "checkpoints" / (claim.job.id + ".ckpt");
    opt.assembly_cache = options_.assembly_cache;
    opt.threads = options_.runner_threads;
    opt.resume = true;
    opt.max_steps = options_.max_steps;
    opt.max_particles = options_.max_particles;
    return opt;
}

// The payload's size and SHA-256 go into the catalog with the summary; a newer attempt that
// owns the job by now fences this one out.
std::string WorkerPool::commit_success(const catalog::Claim& claim, const run::Options& opt,
                                       const run::Result& res) {
    catalog::ResultRow row;
    row.job_id = claim.job.id;
    row.summary = res.summary;
    row.payload_path = (std::filesystem::path("payloads") / (claim.job.id + ".h5")).string();
    row.payload_size = static_cast<std::int64_t>(std::filesystem::file_size(opt.payload));
    row.payload_sha256 = sha256_file_hex(opt.payload);
    row.steps = res.steps;
    row.wall_time_s = res.wall_time_s;
    row.code_version = options_.code_version;
    bool ok = catalog_.finish_success(claim.job.id, claim.attempt, row);
    log::write(ok ? log::Level::info : log::Level::warn, "job.succeeded",
               ok ? "payload stored" : "finished, but a newer attempt owns the job (fenced)",
               claim.job.id, {},
               {{"attempt", claim.attempt},
                {"steps", res.steps},
                {"wall_time_s", res.wall_time_s},
                {"payload_bytes", row.payload_size},
                {"sha256", row.payload_sha256}});
    return "succeeded";
}

// The runner stopped at a checkpoint: for a cancel, for the wall-time limit, or for a drain
// (then the job queues again and resumes from the checkpoint after the restart).
std::string WorkerPool::commit_stop(const catalog::Claim& claim, const Running& r,
                                    const std::function<void()>& discard_files) {
    if (r.cancel) {
        discard_files();
        catalog_.finish_cancelled(claim.job.id, claim.attempt);
        log::info("job.cancelled", "cancelled at a checkpoint", claim.job.id, {},
                  {{"attempt", claim.attempt}});
        return "cancelled";
    }
    if (r.wall_exceeded) {
        discard_files();
        catalog_.finish_failure(claim.job.id, claim.attempt, spec::codes::wall_time_exceeded,
                                "user",
                                "the job ran longer than the per-job wall-time limit of " +
                                    std::to_string(options_.max_wall_time_s) + " s",
                                false, options_.max_attempts);
        log::warn("job.failed", "wall-time limit exceeded", claim.job.id,
                  spec::codes::wall_time_exceeded, {{"attempt", claim.attempt}, {"kind", "user"}});
        return "failed";
    }
    catalog_.requeue_interrupted(claim.job.id, claim.attempt, "daemon shutdown");
    log::info("job.requeued", "checkpointed for shutdown; resumes after restart", claim.job.id, {},
              {{"attempt", claim.attempt}});
    return "interrupted";
}

void WorkerPool::run_one(catalog::Claim claim) {
    auto r = std::make_shared<Running>();
    r->job_id = claim.job.id;
    r->attempt = claim.attempt;
    {
        std::lock_guard lk(mu_);
        if (stop_) r->drain = true;
        if (claim.job.cancel_requested) r->cancel = true;
        running_[r->job_id] = r;
    }
    // However the attempt ends, a commit that throws included, its slot is free again: the
    // monitor's and join()'s "nothing running" depend on it.
    struct FreeSlot {
        WorkerPool& pool;
        const catalog::Claim& claim;
        ~FreeSlot() {
            {
                std::lock_guard lk(pool.mu_);
                pool.running_.erase(claim.job.id);
                if (--pool.running_per_owner_[claim.job.owner] <= 0)
                    pool.running_per_owner_.erase(claim.job.owner);
                ++pool.wake_;  // a slot of this owner is free: a worker waiting on the cap may
                               // claim now
            }
            pool.cv_.notify_all();
        }
    } free_slot{*this, claim};
    const run::Options opt = attempt_options(claim);
    Control control(*this, r);
    auto t0 = Clock::now();
    log::info("job.started", "attempt started", claim.job.id, {},
              {{"attempt", claim.attempt}, {"owner", claim.job.owner}});
    std::string final_state;
    auto spec = nlohmann::json::parse(claim.job.spec);
    const CrashScope crash_scope(claim.job.id);  // a fault in this thread is this job's
    const auto requeued = [&] {
        const auto j = catalog_.get_job(claim.job.id);
        return j && j->state == "queued";
    };
    // A job that ends cancelled or failed (not queued again) resumes from nothing: its partial
    // payload and checkpoint would only fill the disk, and so would its packing's generation
    // checkpoint unless another job will generate the same packing. Where the end is known
    // before it is committed they go first, so that no client sees an ended job with files left.
    bool files_discarded = false;
    const auto discard_files = [&] {
        if (options_.keep_failed_files) return;
        std::error_code ec;
        for (const auto& f : store::partial_files_for(opt.payload)) std::filesystem::remove(f, ec);
        std::filesystem::remove(opt.checkpoint, ec);
        try {
            discard_generation_checkpoint(catalog_, options_.assembly_cache, claim.job.id,
                                          claim.job.spec);
        } catch (const std::exception& e) {
            log::warn("job.notice", std::string("generation checkpoint kept: ") + e.what(),
                      claim.job.id);
        }
        files_discarded = true;
    };
    try {
        const run::Result res = runner_.execute(spec, opt, control);
        final_state = commit_success(claim, opt, res);
    } catch (const run::Cancelled&) {
        final_state = commit_stop(claim, *r, discard_files);
    } catch (const run::RunError& e) {
        bool system = e.kind() == run::ErrorKind::system;
        if (!system) discard_files();  // a user error is not retried
        catalog_.finish_failure(claim.job.id, claim.attempt, e.code(), system ? "system" : "user",
                                e.what(), system, options_.max_attempts);
        final_state = "failed";
        log::write(system ? log::Level::error : log::Level::warn,
                   requeued() ? "job.retry" : "job.failed", e.what(), claim.job.id, e.code(),
                   {{"attempt", claim.attempt}, {"kind", system ? "system" : "user"}});
    } catch (const std::exception& e) {
        catalog_.finish_failure(claim.job.id, claim.attempt, spec::codes::internal_error, "system",
                                e.what(), true, options_.max_attempts);
        final_state = "failed";
        log::error(requeued() ? "job.retry" : "job.failed", e.what(), claim.job.id,
                   spec::codes::internal_error, {{"attempt", claim.attempt}, {"kind", "system"}});
    }
    // A system error may be retried: its files go only once it is known not to be.
    if (!files_discarded && (final_state == "cancelled" || final_state == "failed") && !requeued())
        discard_files();
    // A Series IV job may have stored stages. A store of another job that a kill cut short is
    // older than an hour; one in progress is not.
    using namespace std::chrono_literals;
    trim_stage_cache(options_.assembly_cache, options_.stage_cache_bytes,
                     std::filesystem::file_time_type::clock::now() - 1h);
    metrics_.observe_job(final_state, std::chrono::duration<double>(Clock::now() - t0).count());
}

void WorkerPool::monitor_loop() {
    auto last_renew = Clock::now();
    for (;;) {
        {
            std::unique_lock lk(mu_);
            cv_.wait_for(lk, std::chrono::milliseconds(200),
                         [&] { return stop_ && running_.empty(); });
            if (stop_ && running_.empty()) return;
        }
        // Cancels recorded by any path (HTTP, a previous boot) reach the runner from here.
        std::vector<std::string> cancelling;
        try {
            cancelling = catalog_.cancelling_job_ids();
        } catch (const std::exception&) {
        }
        bool renew = Clock::now() - last_renew > std::chrono::milliseconds(options_.lease_ms / 3);
        if (renew) last_renew = Clock::now();
        double pss = 0;
        std::lock_guard lk(mu_);
        for (const auto& id : cancelling) {
            auto it = running_.find(id);
            if (it != running_.end()) it->second->cancel = true;
        }
        for (auto& [id, r] : running_) {
            pss += r->pss;
            if (options_.max_wall_time_s > 0 &&
                std::chrono::duration<double>(Clock::now() - r->started).count() >
                    options_.max_wall_time_s) {
                r->wall_exceeded = true;
            }
            if (renew) catalog_.renew_lease(id, r->attempt, options_.lease_ms);
        }
        metrics_.set_particle_steps_per_s(pss);
    }
}

}  // namespace demlab::server::jobs
