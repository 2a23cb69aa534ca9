#include "daemon.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <set>

#include "api/payload_cache.hpp"
#include "commit_metrics.hpp"
#include "common/log.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "jobs/cache_hygiene.hpp"
#include "jobs/crash_record.hpp"
#include "ops/backup.hpp"
#include "ops/retention.hpp"
#include "store/atomic_file.hpp"

namespace demlab::server {

namespace {

std::filesystem::path catalog_file(const std::filesystem::path& data) {
    return data / "catalog.sqlite";
}

bool valid_user_name(const std::string& n) {
    if (n.empty() || n.size() > 64) return false;
    for (char c : n) {
        bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                  c == '_' || c == '-' || c == '.';
        if (!ok) return false;
    }
    return n != "local";
}

}  // namespace

bool is_loopback(const std::string& a) {
    return a == "localhost" || a == "::1" || a.rfind("127.", 0) == 0;
}

int user_add(const std::filesystem::path& data_dir, const std::string& name, bool admin,
             double expires_in_days) {
    if (!valid_user_name(name)) {
        std::cerr << "demlabd: invalid user name '" << name
                  << "' (1-64 characters of [A-Za-z0-9_.-], not 'local')\n";
        return 2;
    }
    store::create_directories_durably(data_dir);
    catalog::Catalog cat(catalog_file(data_dir), {});
    std::string token = random_hex(32);  // 256 bits from getrandom(2)
    std::optional<std::int64_t> lifetime;
    if (expires_in_days > 0) lifetime = static_cast<std::int64_t>(expires_in_days * 86400000.0);
    cat.add_user(name, sha256_hex(token), admin ? "admin" : "user", lifetime);
    std::cout << token << "\n";
    std::cerr << "demlabd: user '" << name << "' (" << (admin ? "admin" : "user")
              << ") added; the token above is shown only once";
    if (lifetime) std::cerr << "; it expires at " << rfc3339(now_ms() + *lifetime);
    std::cerr << "\n";
    return 0;
}

int user_list(const std::filesystem::path& data_dir) {
    catalog::Catalog cat(catalog_file(data_dir), {});
    for (const auto& u : cat.list_users()) {
        std::cout << u.name << "\t" << u.role << "\t" << rfc3339(u.created_at) << "\t"
                  << (u.revoked_at ? "revoked " + rfc3339(*u.revoked_at) : "active") << "\t"
                  << (u.expires_at ? "expires " + rfc3339(*u.expires_at) : "no expiry") << "\n";
    }
    return 0;
}

int user_revoke(const std::filesystem::path& data_dir, const std::string& name) {
    catalog::Catalog cat(catalog_file(data_dir), {});
    if (!cat.revoke_user(name)) {
        std::cerr << "demlabd: no active user '" << name << "'\n";
        return 1;
    }
    std::cerr << "demlabd: user '" << name << "' revoked\n";
    return 0;
}

int backup_cmd(const std::filesystem::path& data_dir, const std::filesystem::path& dir,
               const std::string& code_version) {
    try {
        auto rep = ops::backup(data_dir, dir, code_version);
        std::cout << "backup of " << data_dir.string() << " in " << dir.string()
                  << ": catalog (schema v" << rep.schema_version << ") + " << rep.payloads
                  << " payloads, " << rep.bytes << " bytes; manifest " << (dir / "manifest.json")
                  << "\n";
        if (rep.purged_meanwhile > 0) {
            std::cout << rep.purged_meanwhile
                      << " payloads were deleted by retention while the backup ran (marked "
                         "purged in the copy)\n";
        }
        for (const auto& p : rep.problems) std::cerr << "demlabd backup: " << p << "\n";
        if (!rep.problems.empty()) {
            std::cerr << "demlabd backup: " << rep.problems.size()
                      << " payloads left out (listed under 'problems' in manifest.json)\n";
            return 1;
        }
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "demlabd backup: " << e.what() << "\n";
        return 1;
    }
}

int restore_cmd(const std::filesystem::path& dir, const std::filesystem::path& data_dir) {
    try {
        auto rep = ops::restore(dir, data_dir);
        std::cout << "restored " << dir.string() << " into " << data_dir.string()
                  << ": catalog (schema v" << rep.schema_version << ") + " << rep.payloads
                  << " payloads, " << rep.bytes << " bytes, all SHA-256 verified; start it with "
                  << "'demlabd --data " << data_dir.string() << "'\n";
        return 0;
    } catch (const std::exception& e) {
        std::cerr << "demlabd restore: refused: " << e.what() << "\n";
        return 1;
    }
}

int verify_backup_cmd(const std::filesystem::path& dir) {
    auto problems = ops::verify_backup(dir);
    for (const auto& p : problems) std::cerr << "demlabd verify-backup: " << p << "\n";
    if (!problems.empty()) return 1;
    std::cout << dir.string() << ": manifest and catalog verify\n";
    return 0;
}

namespace {
// Signals are taken synchronously by the main thread; block them before any thread starts.
sigset_t block_stop_signals() {
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
    signal(SIGPIPE, SIG_IGN);
    return sigs;
}

// Who may reach the daemon: no users means quickstart mode, loopback only; and what the log
// must say about it. 3 when the start is refused.
std::optional<int> refuse_or_warn_access(catalog::Catalog& cat, const DaemonConfig& cfg) {
    if (cat.active_user_count() == 0 && !is_loopback(cfg.http.address)) {
        log::error("daemon.refused", "refusing to bind " + cfg.http.address +
                                         " with no users configured (quickstart mode is "
                                         "loopback-only); add one with 'demlabd user add NAME "
                                         "--data DIR'");
        return 3;
    }
    if (cat.active_user_count() == 0) {
        log::warn("daemon.single_user",
                  "quickstart mode: no users, so every client that reaches " + cfg.http.address +
                      " acts as the one user 'local' and may cancel any job; on a shared "
                      "machine add users first ('demlabd user add NAME --data DIR')");
    }
    if (!cfg.http.tls() && !is_loopback(cfg.http.address)) {
        log::warn("daemon.cleartext",
                  "serving plain HTTP on " + cfg.http.address +
                      ": bearer tokens and results cross the network unencrypted; give "
                      "--tls-cert and --tls-key, or put a TLS reverse proxy in front");
    }
    return std::nullopt;
}

// The jobs the previous process left running. Under threads every running attempt of an older
// boot died with it and is requeued (or ended) now; under Slurm they may still run in the
// cluster, and `active` lists them. 3 when the executor cannot take them over.
std::optional<int> reconcile_attempts(catalog::Catalog& cat, const DaemonConfig& cfg,
                                      const std::string& boot_id, std::set<std::string>& active) {
    const bool on_slurm = cfg.executor == "slurm";
    for (const auto& a : cat.active_attempts()) {
        active.insert(a.job_id);
        // Switching a data directory from Slurm back to threads while its jobs still run in
        // the cluster would start them a second time here.
        if (!on_slurm && a.executor_ref && a.executor_ref->rfind("slurm:", 0) == 0) {
            log::error("daemon.refused",
                       "job " + a.job_id + " is still running under Slurm (" + *a.executor_ref +
                           "); start with '--executor slurm' to reconcile it, or cancel it first");
            return 3;
        }
    }
    if (on_slurm) return std::nullopt;
    auto rep =
        cat.recover(boot_id, cfg.workers.max_attempts, jobs::read_crash_record(cfg.data_dir));
    jobs::clear_crash_record(cfg.data_dir);  // charged now
    if (rep.requeued + rep.cancelled + rep.failed > 0) {
        log::warn(
            "daemon.recovery", "jobs left running by the previous process reconciled", {}, {},
            {{"requeued", rep.requeued}, {"cancelled", rep.cancelled}, {"failed", rep.failed}});
    }
    active.clear();
    return std::nullopt;
}

// A partial payload with a checkpoint is the state a requeued job resumes from; one without
// belongs to an attempt that cannot resume, and is removed, as are both of a job that has
// ended (cancelled or failed while the daemon was down) -- unless its job may still be
// writing it on a cluster node, or the operator keeps them. Then what kills left half-written,
// and generation checkpoints no job needs: nothing that a live writer may still be using
// (jobs/cache_hygiene.hpp). Under Slurm the writers run on other hosts, where a temporary's pid
// says nothing: only those an hour old go.
void remove_leftovers(catalog::Catalog& cat, const DaemonConfig& cfg,
                      const std::set<std::string>& active,
                      std::filesystem::file_time_type started) {
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(cfg.data_dir / "payloads", ec)) {
        if (e.path().extension() != ".partial") continue;
        const auto job_id = e.path().stem().stem().string();  // <id>.h5.partial
        if (active.count(job_id)) continue;
        const auto ckpt = cfg.data_dir / "checkpoints" / (job_id + ".ckpt");
        const auto job = cat.get_job(job_id);
        const bool ended = job && catalog::is_terminal(job->state);
        if (!std::filesystem::exists(ckpt, ec) || (ended && !cfg.workers.keep_failed_files)) {
            std::filesystem::remove(e.path(), ec);
            std::filesystem::remove(ckpt, ec);
        }
    }
    using namespace std::chrono_literals;
    auto swept = jobs::sweep_stale_temporaries(
        {cfg.data_dir / "payloads", cfg.data_dir / "checkpoints", cfg.workers.assembly_cache},
        cfg.executor == "slurm" ? started - 1h : started);
    for (auto& p : jobs::sweep_assembly_cache(cat, cfg.workers.assembly_cache,
                                              !cfg.workers.keep_failed_files))
        swept.push_back(std::move(p));
    if (!swept.empty()) {
        nlohmann::json names = nlohmann::json::array();
        for (const auto& p : swept) names.push_back(p.filename().string());
        log::info("daemon.swept", "removed files that killed writes left and no job needs", {}, {},
                  {{"files", names}});
    }
    // Stages beyond the bound, and stores that a kill cut short (logged as cache.trimmed).
    jobs::trim_stage_cache(cfg.workers.assembly_cache, cfg.workers.stage_cache_bytes,
                           cfg.executor == "slurm" ? started - 1h : started);
}

// The port (DATA/demlabd.port, for scripts that asked for port 0), the listening line on
// standard output, and the settings in the log.
void announce(const DaemonConfig& cfg, catalog::Catalog& cat, const http::HttpServer& server,
              const jobs::JobControl& control) {
    {
        std::ofstream pf(cfg.data_dir / "demlabd.port.tmp");
        pf << server.port() << "\n";
    }
    std::filesystem::rename(cfg.data_dir / "demlabd.port.tmp", cfg.data_dir / "demlabd.port");
    std::cout << "demlabd listening on " << (cfg.http.tls() ? "https://" : "") << cfg.http.address
              << ":" << server.port() << std::endl;
    auto days = [](const std::optional<std::int64_t>& ms) -> nlohmann::json {
        if (!ms) return "keep";
        return static_cast<double>(*ms) / 86400000.0;
    };
    const std::string url = std::string(cfg.http.tls() ? "https://" : "http://") +
                            cfg.http.address + ":" + std::to_string(server.port());
    log::info("daemon.started", "listening on " + url, {}, {},
              {{"address", cfg.http.address},
               {"port", server.port()},
               {"scheme", cfg.http.tls() ? "https" : "http"},
               {"data", cfg.data_dir.string()},
               {"code_version", cfg.service.code_version},
               {"runner", cfg.service.runner_name},
               {"executor", cfg.executor},
               {"workers", control.worker_count()},
               {"spec", "demlab::spec"},
               {"auth", cat.active_user_count() == 0 ? "quickstart(local)" : "bearer"},
               {"retention_failed_days", days(cfg.retention.failed_ms)},
               {"retention_succeeded_days", days(cfg.retention.succeeded_ms)}});
}

// One daemon per data directory: the catalog's single-writer rule and the recovery reasoning
// (every running attempt of an older boot is dead) depend on it. The lock is held until exit.
bool lock_data_dir(const std::filesystem::path& data_dir) {
    const int fd = ::open((data_dir / "demlabd.lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (fd >= 0 && ::flock(fd, LOCK_EX | LOCK_NB) == 0) return true;
    log::error("daemon.locked", "another demlabd is using data directory " + data_dir.string());
    return false;
}

// The threads executor's runner (under Slurm the nodes run the physics, `demlab run`).
std::unique_ptr<jobs::JobRunner> make_runner(const DaemonConfig& cfg) {
    if (cfg.runner == "fake") return jobs::make_fake_runner(cfg.fake);
    return jobs::make_real_runner();
}

}  // namespace

int run_daemon(DaemonConfig cfg) {
    sigset_t sigs = block_stop_signals();
    // Files written before this moment by a process now dead are a kill's leftovers.
    const auto started = std::filesystem::file_time_type::clock::now();
    store::create_directories_durably(cfg.data_dir);
    if (!lock_data_dir(cfg.data_dir)) return 3;
    std::string boot_id = new_id("b");
    catalog::WriterOptions wo;
    wo.synchronous = cfg.sqlite_synchronous;
    catalog::Catalog cat(catalog_file(cfg.data_dir), wo);
    if (auto rc = refuse_or_warn_access(cat, cfg)) return *rc;
    const bool on_slurm = cfg.executor == "slurm";
    std::set<std::string> active;
    if (auto rc = reconcile_attempts(cat, cfg, boot_id, active)) return *rc;
    remove_leftovers(cat, cfg, active, started);

    jobs::install_crash_record(cfg.data_dir);
    std::unique_ptr<jobs::JobRunner> runner = on_slurm ? nullptr : make_runner(cfg);
    metrics::Registry reg;
    CommitMetrics commit_metrics(cat.writer(), reg);
    auto spec = job::make_spec_gateway();
    std::unique_ptr<api::PayloadAccess> payloads = api::make_payload_access();
    if (payloads && cfg.dataset_cache_bytes > 0)
        payloads = std::make_unique<api::CachedPayloadAccess>(std::move(payloads),
                                                              cfg.dataset_cache_bytes);
    cfg.workers.data_dir = cfg.data_dir;
    cfg.workers.boot_id = boot_id;
    std::unique_ptr<jobs::WorkerPool> pool;
    std::unique_ptr<jobs::SlurmExecutor> cluster;
    jobs::JobControl* control = nullptr;
    if (on_slurm) {
        cluster = std::make_unique<jobs::SlurmExecutor>(cat, reg, cfg.workers, cfg.slurm);
        try {
            cluster->check_cluster();
        } catch (const std::exception& e) {
            log::error("daemon.slurm_unusable", e.what());
            return 3;
        }
        control = cluster.get();
    } else {
        pool = std::make_unique<jobs::WorkerPool>(cat, *runner, reg, cfg.workers);
        control = pool.get();
    }
    auto stop_jobs = [&] {
        if (pool) {
            pool->drain();
            pool->join();
        }
        if (cluster) cluster->stop();
    };
    cfg.service.data_dir = cfg.data_dir;
    cfg.service.max_particles = cfg.workers.max_particles;
    cfg.service.assembly_cache = cfg.workers.assembly_cache;
    cfg.service.runner_name = runner ? runner->name() : "slurm: demlab run on cluster nodes";
    api::Services svc{cat, *spec, *control, reg, payloads.get(), cfg.service};
    svc.analyse = api::make_campaign_analyser();
    if (pool) pool->start();
    if (cluster) cluster->start();
    ops::RetentionTask retention(cat, cfg.data_dir, cfg.retention, cfg.retention_interval_ms, reg);
    retention.start();
    http::HttpServer server(cfg.http, svc);
    try {
        server.start();
    } catch (const std::exception& e) {
        log::error("daemon.listen_failed", "cannot listen on " + cfg.http.address + ":" +
                                               std::to_string(cfg.http.port) + ": " + e.what());
        retention.stop();
        stop_jobs();
        return 3;
    }
    announce(cfg, cat, server, *control);

    int sig = 0;
    sigwait(&sigs, &sig);
    // Drain: refuse submissions (503), let running jobs checkpoint and requeue, then exit.
    // Under Slurm the jobs keep running in the cluster; the next boot adopts them.
    log::info("daemon.draining",
              "signal " + std::to_string(sig) +
                  (on_slurm ? ": refusing submissions; cluster jobs keep running"
                            : ": refusing submissions, checkpointing running jobs"));
    svc.draining = true;
    // The runners start checkpointing first: stopping retention waits for a sweep in progress,
    // which may take long on a large catalog, and the service manager's stop timeout runs.
    if (pool) pool->drain();
    retention.stop();
    stop_jobs();
    server.stop();
    std::error_code ec;
    std::filesystem::remove(cfg.data_dir / "demlabd.port", ec);
    log::info("daemon.stopped", "drained and stopped");
    return 0;
}

}  // namespace demlab::server
