#include "jobs/slurm_executor.hpp"

#include <algorithm>
#include <cstdlib>

#include "common/log.hpp"
#include "common/sha256.hpp"
#include "job/run_files.hpp"
#include "jobs/cache_hygiene.hpp"
#include "jobs/progress_row.hpp"
#include "spec/codes.hpp"
#include "store/atomic_file.hpp"
#include "store/payload_writer.hpp"

namespace demlab::server::jobs {

namespace fs = std::filesystem;
using job::progress_from_json;
using job::read_json_file;
using job::write_text_atomically;

namespace {

constexpr const char* k_ref_prefix = "slurm:";
constexpr auto k_submit_backoff = std::chrono::seconds(5);
constexpr auto k_scancel_repeat = std::chrono::seconds(10);

bool slurm_time_ok(const std::string& t) {
    // Slurm's --time forms: M, M:S, H:M:S, D-H, D-H:M, D-H:M:S, or "UNLIMITED"/"INFINITE".
    if (t.empty() || t == "UNLIMITED" || t == "INFINITE") return true;
    int colons = 0, dashes = 0;
    bool digit = false;
    for (char c : t) {
        if (c >= '0' && c <= '9') {
            digit = true;
        } else if (c == ':') {
            ++colons;
            if (!digit) return false;
            digit = false;
        } else if (c == '-') {
            ++dashes;
            if (!digit || colons) return false;
            digit = false;
        } else {
            return false;
        }
    }
    return digit && colons <= 2 && dashes <= 1;
}

bool slurm_name_ok(const std::string& s) {
    return std::all_of(s.begin(), s.end(), [](char c) {
        return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '-' || c == '.';
    });
}

}  // namespace

std::string validate(const SlurmOptions& o) {
    if (!slurm_name_ok(o.partition)) {
        return "--slurm-partition '" + o.partition +
               "' is not a partition name (letters, digits, '_', '-', '.')";
    }
    if (!slurm_name_ok(o.account)) {
        return "--slurm-account '" + o.account +
               "' is not an account name (letters, digits, '_', '-', '.')";
    }
    if (!slurm_name_ok(o.qos)) return "--slurm-qos '" + o.qos + "' is not a QOS name";
    if (!slurm_time_ok(o.time_limit)) {
        return "--slurm-time-limit '" + o.time_limit +
               "' is not a Slurm time (allowed: MM, MM:SS, HH:MM:SS, D-HH, D-HH:MM, D-HH:MM:SS, "
               "UNLIMITED)";
    }
    if (o.demlab_binary.empty() || !o.demlab_binary.is_absolute()) {
        return "--slurm-demlab '" + o.demlab_binary.string() +
               "' must be an absolute path to the demlab binary as the nodes see it";
    }
    for (const auto& a : o.sbatch_args) {
        if (a.rfind("--", 0) != 0) {
            return "--slurm-sbatch-arg '" + a + "' must be one long sbatch option (--name=value)";
        }
    }
    return {};
}

SlurmExecutor::SlurmExecutor(catalog::Catalog& catalog, metrics::Registry& metrics,
                             WorkerOptions workers, SlurmOptions options)
    : catalog_(catalog),
      metrics_(metrics),
      workers_(std::move(workers)),
      options_(std::move(options)),
      cli_({options_.bin_dir, options_.command_timeout_ms}) {
    // The batch script runs elsewhere, in its job directory: every path in it must be absolute.
    workers_.data_dir = fs::absolute(workers_.data_dir).lexically_normal();
    if (!workers_.assembly_cache.empty()) {
        workers_.assembly_cache = fs::absolute(workers_.assembly_cache).lexically_normal();
    }
    store::create_directories_durably(workers_.data_dir / "payloads");
    store::create_directories_durably(workers_.data_dir / "checkpoints");
    store::create_directories_durably(workers_.data_dir / "slurm");
}

SlurmExecutor::~SlurmExecutor() { stop(); }

void SlurmExecutor::check_cluster() const {
    if (!cli_.squeue()) {
        throw std::runtime_error(
            "--executor slurm: squeue does not answer (is slurmctld reachable, SLURM_CONF set, "
            "--slurm-bin-dir right?)");
    }
    if (!options_.partition.empty()) {
        auto r = cli_.show_partition(options_.partition);
        if (!r.ok()) {
            throw std::runtime_error("--slurm-partition '" + options_.partition +
                                     "': the cluster has no such partition (scontrol: " +
                                     r.err.substr(0, r.err.find('\n')) + ")");
        }
    }
}

void SlurmExecutor::start() {
    // Adopt: every running attempt belongs to a Slurm job (or to a submission that a dead
    // daemon did not get to record, resolved by job name on the first poll).
    for (const auto& a : catalog_.active_attempts()) {
        Tracked t;
        t.job_id = a.job_id;
        t.owner = a.owner;
        t.attempt = a.attempt;
        t.cancel = a.state == "cancelling";
        if (a.executor_ref && a.executor_ref->rfind(k_ref_prefix, 0) == 0) {
            t.slurm_id = a.executor_ref->substr(std::string(k_ref_prefix).size());
        }
        tracked_[a.job_id] = t;
    }
    if (!tracked_.empty()) {
        log::info("slurm.adopted", "following jobs submitted by an earlier boot", {}, {},
                  {{"jobs", tracked_.size()}});
    }
    thread_ = std::thread([this] { loop(); });
}

void SlurmExecutor::stop() {
    {
        std::lock_guard lk(mu_);
        stop_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
}

void SlurmExecutor::notify_new_work() {
    {
        std::lock_guard lk(mu_);
        wake_ = true;
    }
    cv_.notify_all();
}

void SlurmExecutor::cancel(const std::string& job_id) {
    {
        std::lock_guard lk(mu_);
        cancels_.insert(job_id);
        wake_ = true;
    }
    cv_.notify_all();
}

void SlurmExecutor::loop() {
    for (;;) {
        try {
            poll_once();
        } catch (const std::exception& e) {
            // One bad poll (catalog busy, a file system hiccup) must not end the dispatcher.
            log::error("slurm.poll_failed", e.what(), {}, spec::codes::internal_error);
        }
        std::unique_lock lk(mu_);
        cv_.wait_for(lk, std::chrono::milliseconds(options_.poll_ms),
                     [&] { return stop_ || wake_; });
        if (stop_) return;
        wake_ = false;
    }
}

void SlurmExecutor::poll_once() {
    std::set<std::string> cancels;
    {
        std::lock_guard lk(mu_);
        cancels.swap(cancels_);
    }
    for (const auto& id : catalog_.cancelling_job_ids()) cancels.insert(id);
    for (const auto& id : cancels) {
        auto it = tracked_.find(id);
        if (it != tracked_.end()) it->second.cancel = true;
    }

    auto queue = cli_.squeue();
    if (!queue) {
        // The controller is down or slow: decide nothing (a job is not lost because its
        // scheduler is unreachable) and submit nothing.
        if (Clock::now() - last_squeue_warning_ > std::chrono::seconds(30)) {
            last_squeue_warning_ = Clock::now();
            log::warn("slurm.unreachable", "squeue failed; jobs keep their state until it answers");
        }
        return;
    }
    std::map<std::string, QueueEntry> by_id, by_name;
    for (const auto& e : *queue) {
        if (e.name.rfind("demlab-", 0) != 0) continue;
        by_id[e.slurm_id] = e;
        by_name[e.name] = e;
    }
    int running = 0;
    // Following a job may cost an scontrol call: a stop leaves the rest to the next boot, which
    // finds each job by its name.
    for (auto it = tracked_.begin(); it != tracked_.end() && !stopping();) {
        bool done = false;
        try {
            follow(it->second, by_id, by_name, done);
        } catch (const std::exception& e) {
            // One job's trouble (a payload unreadable for a moment) must not stall the others;
            // it is looked at again on the next poll.
            log::error("slurm.follow_failed", e.what(), it->first, spec::codes::internal_error);
        }
        if (done) {
            it = tracked_.erase(it);
        } else {
            if (it->second.phase == SlurmPhase::running) ++running;
            ++it;
        }
    }
    running_ = running;
    if (!stopping()) submit_more();
}

bool SlurmExecutor::stopping() {
    std::lock_guard lk(mu_);
    return stop_;
}

void SlurmExecutor::follow(Tracked& t, const std::map<std::string, QueueEntry>& by_id,
                           const std::map<std::string, QueueEntry>& by_name, bool& done) {
    SlurmJobPaths paths(workers_.data_dir, t.job_id);
    if (t.slurm_id.empty()) {
        auto n = by_name.find(slurm_job_name(t.job_id, t.attempt));
        if (n != by_name.end()) {
            t.slurm_id = n->second.slurm_id;
            catalog_.set_executor_ref(t.job_id, t.attempt, k_ref_prefix + t.slurm_id);
            log::info("slurm.recovered", "found the Slurm job of an unrecorded submission",
                      t.job_id, {}, {{"attempt", t.attempt}, {"slurm_job_id", t.slurm_id}});
        } else if (!fs::exists(paths.exit_status(t.attempt))) {
            // Claimed, but never reached Slurm (the daemon died before sbatch, or the attempt
            // belonged to the threads executor): back to the queue, nothing ran.
            catalog_.requeue_interrupted(t.job_id, t.attempt, "not submitted to Slurm");
            log::info("job.requeued", "attempt never reached Slurm; queued again", t.job_id, {},
                      {{"attempt", t.attempt}});
            done = true;
            return;
        }
    }
    // "forgotten": slurmctld no longer knows the job (older than MinJobAge, or a submission
    // that only left its exit file); the files are then the whole truth.
    bool forgotten = false;
    auto q = by_id.find(t.slurm_id);
    if (q != by_id.end()) {
        t.phase = slurm_phase(q->second.state);
    } else if (!t.slurm_id.empty()) {
        auto st = cli_.job_state(t.slurm_id);
        if (!st) return;  // scontrol failed: decide next time
        forgotten = st->empty();
        t.phase = forgotten ? SlurmPhase::unknown : slurm_phase(*st);
    } else {
        forgotten = true;
    }

    if (t.phase == SlurmPhase::pending && !t.pending_reported) {
        t.pending_reported = true;
        catalog::ProgressRow row;
        row.stage = "pending";  // queued in Slurm: visible as stage "pending" of a running job
        catalog_.post_progress(t.job_id, t.attempt, row, false);
    }
    if (t.phase == SlurmPhase::running) report_progress(t);

    bool over = is_terminal(t.phase) || forgotten;
    if (t.cancel && !over && !t.slurm_id.empty() &&
        Clock::now() - t.scancel_at > k_scancel_repeat) {
        t.scancel_at = Clock::now();
        bool ok = cli_.scancel(t.slurm_id);
        log::info("slurm.scancel", ok ? "cancel sent to Slurm" : "scancel failed; will retry",
                  t.job_id, {}, {{"attempt", t.attempt}, {"slurm_job_id", t.slurm_id}});
    }

    if (fs::exists(paths.exit_status(t.attempt))) {
        done = settle(t, over);
        return;
    }
    if (over) {
        // Finished (or forgotten) in Slurm without an exit file: give shared storage a moment
        // to show a late file, then decide.
        if (t.gone_since == Clock::time_point{}) t.gone_since = Clock::now();
        if (Clock::now() - t.gone_since >= std::chrono::milliseconds(options_.exit_grace_ms)) {
            done = settle(t, true);
        }
    }
}

void SlurmExecutor::report_progress(Tracked& t) {
    SlurmJobPaths paths(workers_.data_dir, t.job_id);
    std::error_code ec;
    auto mtime = fs::last_write_time(paths.progress(t.attempt), ec);
    if (ec || mtime == t.progress_mtime) return;
    auto j = read_json_file(paths.progress(t.attempt));
    if (!j) return;
    t.progress_mtime = mtime;
    run::Progress p = progress_from_json(*j);
    auto now = Clock::now();
    bool event = now - t.last_event >= std::chrono::milliseconds(workers_.progress_event_ms);
    if (event) t.last_event = now;
    catalog_.post_progress(t.job_id, t.attempt, progress_row(p), event);
}

bool SlurmExecutor::settle(Tracked& t, bool final_phase) {
    SlurmJobPaths paths(workers_.data_dir, t.job_id);
    auto exit = read_json_file(paths.exit_status(t.attempt));
    auto result = read_json_file(paths.result(t.attempt));
    std::string outcome = result ? result->value("outcome", "") : "";
    int rc = exit ? exit->value("rc", -1) : -1;
    nlohmann::json where = {
        {"attempt", t.attempt}, {"slurm_job_id", t.slurm_id}, {"slurm_state", phase_name(t.phase)}};
    if (exit) where["exit_status"] = rc;
    const std::string log_hint = " (see " + paths.output(t.attempt).string() + ")";

    if (exit && rc == 0 && outcome == "succeeded" && fs::exists(paths.payload)) {
        // A cancel that raced with the last step loses: the work is done and durable.
        catalog::ResultRow row;
        row.job_id = t.job_id;
        row.summary = result->value("summary", nlohmann::json::object());
        row.payload_path = (fs::path("payloads") / (t.job_id + ".h5")).string();
        row.payload_size = static_cast<std::int64_t>(fs::file_size(paths.payload));
        row.payload_sha256 = sha256_file_hex(paths.payload);
        row.steps = result->value("steps", std::int64_t{0});
        row.wall_time_s = result->value("wall_time_s", 0.0);
        row.code_version = row.summary.is_object() && row.summary.contains("code_version") &&
                                   row.summary["code_version"].is_string()
                               ? row.summary["code_version"].get<std::string>()
                               : workers_.code_version;
        bool ok = catalog_.finish_success(t.job_id, t.attempt, row);
        where["sha256"] = row.payload_sha256;
        log::write(ok ? log::Level::info : log::Level::warn, "job.succeeded",
                   ok ? "payload stored" : "finished, but a newer attempt owns the job (fenced)",
                   t.job_id, {}, where);
        finish(t, "succeeded");
        return true;
    }
    if (exit && outcome == "failed") {
        std::string kind = result->value("kind", "system");
        std::string code = result->value("code", std::string(spec::codes::internal_error));
        bool system = kind == "system";
        catalog_.finish_failure(t.job_id, t.attempt, code, system ? "system" : "user",
                                result->value("message", ""), system, workers_.max_attempts);
        log::write(system ? log::Level::error : log::Level::warn,
                   system && t.attempt < workers_.max_attempts ? "job.retry" : "job.failed",
                   result->value("message", ""), t.job_id, code, where);
        finish(t, "failed");
        return true;
    }
    // No usable result: the run was interrupted (SIGTERM honoured with a checkpoint), crashed,
    // or never finished. What Slurm says decides, so wait for its final word.
    if (!final_phase && !t.cancel) return false;
    if (t.cancel || t.phase == SlurmPhase::cancelled) {
        catalog_.finish_cancelled(t.job_id, t.attempt);
        log::info("job.cancelled",
                  t.cancel ? "cancelled in Slurm" : "cancelled outside demlabd (scancel)", t.job_id,
                  {}, where);
        finish(t, "cancelled");
        return true;
    }
    if (t.phase == SlurmPhase::timeout) {
        std::string msg =
            "the Slurm job reached its time limit" +
            (options_.time_limit.empty() ? std::string() : " of " + options_.time_limit) +
            "; it stopped at its last checkpoint";
        catalog_.finish_failure(t.job_id, t.attempt, spec::codes::wall_time_exceeded, "user", msg,
                                false, workers_.max_attempts);
        log::warn("job.failed", msg, t.job_id, spec::codes::wall_time_exceeded, where);
        finish(t, "failed");
        return true;
    }
    std::string msg = exit ? "demlab run exited with status " + std::to_string(rc) +
                                 " without a result" + log_hint
                           : std::string("the Slurm job ended (") + phase_name(t.phase) +
                                 ") without an exit status: node failure or killed" + log_hint;
    bool retried = t.attempt < workers_.max_attempts;
    catalog_.finish_failure(t.job_id, t.attempt, spec::codes::cluster_job_lost, "system", msg, true,
                            workers_.max_attempts);
    log::error(retried ? "job.retry" : "job.failed",
               msg + (retried ? "; resubmitted, resumes from its checkpoint" : ""), t.job_id,
               spec::codes::cluster_job_lost, where);
    finish(t, "failed");
    return true;
}

void SlurmExecutor::finish(Tracked& t, const std::string& state) {
    metrics_.observe_job(state, std::chrono::duration<double>(Clock::now() - t.started).count());
    if (state != "succeeded") discard_files_if_ended(t);
    using namespace std::chrono_literals;
    trim_stage_cache(workers_.assembly_cache, workers_.stage_cache_bytes,
                     fs::file_time_type::clock::now() - 1h);
}

// As the threads executor does: a job that ended cancelled or failed (not queued again for
// another attempt) resumes from nothing, so its partial payload, its checkpoint and, unless a
// job that will still run needs it, its packing's generation checkpoint would only fill the disk.
// The attempt's script, output and result files stay in slurm/<id>/ for the operator.
void SlurmExecutor::discard_files_if_ended(const Tracked& t) {
    if (workers_.keep_failed_files) return;
    const auto job = catalog_.get_job(t.job_id);
    if (!job || (job->state != "failed" && job->state != "cancelled")) return;
    const SlurmJobPaths paths(workers_.data_dir, t.job_id);
    std::error_code ec;
    for (const auto& f : store::partial_files_for(paths.payload)) fs::remove(f, ec);
    fs::remove(paths.checkpoint, ec);
    try {
        discard_generation_checkpoint(catalog_, workers_.assembly_cache, t.job_id, job->spec);
    } catch (const std::exception& e) {
        log::warn("job.notice", std::string("generation checkpoint kept: ") + e.what(), t.job_id);
    }
}

void SlurmExecutor::submit_more() {
    if (Clock::now() < submit_backoff_until_) return;
    std::map<std::string, int> per_owner;
    for (const auto& [id, t] : tracked_) ++per_owner[t.owner];
    // A stop ends the submissions between two sbatch calls (each may take up to its timeout):
    // jobs not submitted stay queued for the next boot, and the drain keeps its bound.
    while (static_cast<int>(tracked_.size()) < options_.max_jobs && !stopping()) {
        std::set<std::string> skip;
        if (options_.max_jobs_per_user > 0) {
            for (const auto& [owner, n] : per_owner) {
                if (n >= options_.max_jobs_per_user) skip.insert(owner);
            }
        }
        auto claim = catalog_.claim_next(workers_.boot_id, workers_.lease_ms, skip);
        if (!claim) return;
        const auto& job = claim->job;
        SlurmJobPaths paths(workers_.data_dir, job.id);
        Tracked t;
        t.job_id = job.id;
        t.owner = job.owner;
        t.attempt = claim->attempt;
        try {
            store::create_directories_durably(paths.dir);
            auto spec = nlohmann::json::parse(job.spec);
            write_text_atomically(paths.spec, spec.dump(), true);
            BatchScriptOptions bo;
            bo.demlab_binary = options_.demlab_binary;
            bo.assembly_cache = workers_.assembly_cache;
            bo.max_steps = workers_.max_steps;
            bo.max_particles = workers_.max_particles;
            write_text_atomically(paths.script(t.attempt),
                                  batch_script(paths, job.id, t.attempt, bo), true);
            SbatchRequest req;
            req.script = paths.script(t.attempt).string();
            req.job_name = slurm_job_name(job.id, t.attempt);
            req.workdir = paths.dir.string();
            req.output = paths.output(t.attempt).string();
            req.partition = options_.partition;
            req.account = options_.account;
            req.time_limit = options_.time_limit;
            req.qos = options_.qos;
            int spec_threads = 1;
            if (spec.contains("numerics") && spec["numerics"].is_object()) {
                spec_threads = spec["numerics"].value("threads", 1);
            }
            req.cpus = std::max(options_.cpus, spec_threads);
            req.extra = options_.sbatch_args;
            t.slurm_id = cli_.sbatch(req);
        } catch (const std::exception& e) {
            catalog_.finish_failure(job.id, t.attempt, spec::codes::cluster_submit_failed, "system",
                                    e.what(), true, workers_.max_attempts);
            log::error(t.attempt < workers_.max_attempts ? "job.retry" : "job.failed", e.what(),
                       job.id, spec::codes::cluster_submit_failed, {{"attempt", t.attempt}});
            submit_backoff_until_ = Clock::now() + k_submit_backoff;
            return;
        }
        // Followed from now on whatever happens next; if the daemon dies before the id is
        // committed, the next boot finds the job by its name.
        std::string slurm_id = t.slurm_id;
        ++per_owner[t.owner];
        tracked_[job.id] = std::move(t);
        log::info("job.submitted", "submitted to Slurm", job.id, {},
                  {{"attempt", claim->attempt}, {"owner", job.owner}, {"slurm_job_id", slurm_id}});
        try {
            catalog_.set_executor_ref(job.id, claim->attempt, k_ref_prefix + slurm_id);
        } catch (const std::exception& e) {
            log::error("slurm.record_failed", e.what(), job.id, spec::codes::internal_error);
        }
    }
}

}  // namespace demlab::server::jobs
