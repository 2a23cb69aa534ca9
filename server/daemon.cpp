#include "daemon.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <signal.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <iostream>

#include "common/sha256.hpp"
#include "common/util.hpp"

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

int user_add(const std::filesystem::path& data_dir, const std::string& name, bool admin) {
    if (!valid_user_name(name)) {
        std::cerr << "demlabd: invalid user name '" << name
                  << "' (1-64 characters of [A-Za-z0-9_.-], not 'local')\n";
        return 2;
    }
    std::filesystem::create_directories(data_dir);
    catalog::Catalog cat(catalog_file(data_dir), {});
    std::string token = random_hex(32);  // 256 bits from /dev/urandom
    cat.add_user(name, sha256_hex(token), admin ? "admin" : "user");
    std::cout << token << "\n";
    std::cerr << "demlabd: user '" << name << "' (" << (admin ? "admin" : "user")
              << ") added; the token above is shown only once\n";
    return 0;
}

int user_list(const std::filesystem::path& data_dir) {
    catalog::Catalog cat(catalog_file(data_dir), {});
    for (const auto& u : cat.list_users()) {
        std::cout << u.name << "\t" << u.role << "\t" << rfc3339(u.created_at) << "\t"
                  << (u.revoked_at ? "revoked " + rfc3339(*u.revoked_at) : "active") << "\n";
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

int run_daemon(DaemonConfig cfg) {
    // Signals are taken synchronously by the main thread; block them before any thread starts.
    sigset_t sigs;
    sigemptyset(&sigs);
    sigaddset(&sigs, SIGTERM);
    sigaddset(&sigs, SIGINT);
    pthread_sigmask(SIG_BLOCK, &sigs, nullptr);
    signal(SIGPIPE, SIG_IGN);

    std::filesystem::create_directories(cfg.data_dir);
    // One daemon per data directory: the catalog's single-writer rule and the recovery
    // reasoning (every running attempt of an older boot is dead) depend on it.
    int lock_fd =
        ::open((cfg.data_dir / "demlabd.lock").c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
    if (lock_fd < 0 || ::flock(lock_fd, LOCK_EX | LOCK_NB) != 0) {
        std::cerr << "demlabd: another demlabd is using data directory " << cfg.data_dir << "\n";
        return 3;
    }
    std::string boot_id = new_id("b");
    catalog::WriterOptions wo;
    wo.synchronous = cfg.sqlite_synchronous;
    catalog::Catalog cat(catalog_file(cfg.data_dir), wo);
    if (cat.active_user_count() == 0 && !is_loopback(cfg.http.address)) {
        std::cerr << "demlabd: refusing to bind " << cfg.http.address
                  << " with no users configured (quickstart mode is loopback-only); add one with "
                     "'demlabd user add NAME --data DIR'\n";
        return 3;
    }
    auto rep = cat.recover(boot_id, cfg.workers.max_attempts);
    if (rep.requeued + rep.cancelled + rep.failed > 0) {
        std::cerr << "demlabd: recovery: " << rep.requeued << " requeued, " << rep.cancelled
                  << " cancelled, " << rep.failed << " failed\n";
    }
    // A partial payload with a checkpoint is the state a requeued job resumes from; one without
    // belongs to an attempt that cannot resume, and is removed.
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(cfg.data_dir / "payloads", ec)) {
        if (e.path().extension() != ".partial") continue;
        const auto job_id = e.path().stem().stem().string();  // <id>.h5.partial
        if (!std::filesystem::exists(cfg.data_dir / "checkpoints" / (job_id + ".ckpt"), ec)) {
            std::filesystem::remove(e.path(), ec);
        }
    }

    std::unique_ptr<jobs::JobRunner> runner;
    if (cfg.runner == "fake") {
        runner = jobs::make_fake_runner(cfg.fake);
    } else if (jobs::have_real_runner()) {
        runner = jobs::make_real_runner();
    } else {
        std::cerr << "demlabd: this build has no experiment runner (src/run); only '--runner fake' "
                     "(for tests) is available\n";
        return 3;
    }
    metrics::Registry reg;
    auto spec = jobs::make_spec_gateway();
    auto payloads = api::make_payload_access();
    cfg.workers.data_dir = cfg.data_dir;
    cfg.workers.boot_id = boot_id;
    jobs::WorkerPool pool(cat, *runner, reg, cfg.workers);
    cfg.service.data_dir = cfg.data_dir;
    cfg.service.assembly_cache = cfg.workers.assembly_cache;
    cfg.service.runner_name = runner->name();
    api::Services svc{cat, *spec, pool, reg, payloads.get(), cfg.service};
    pool.start();
    http::HttpServer server(cfg.http, svc);
    try {
        server.start();
    } catch (const std::exception& e) {
        std::cerr << "demlabd: cannot listen on " << cfg.http.address << ":" << cfg.http.port
                  << ": " << e.what() << "\n";
        pool.drain();
        pool.join();
        return 3;
    }
    {
        std::ofstream pf(cfg.data_dir / "demlabd.port.tmp");
        pf << server.port() << "\n";
    }
    std::filesystem::rename(cfg.data_dir / "demlabd.port.tmp", cfg.data_dir / "demlabd.port");
    std::cout << "demlabd listening on " << cfg.http.address << ":" << server.port() << std::endl;
    std::cerr << "demlabd: runner=" << runner->name() << " workers=" << cfg.workers.workers
              << " spec=" << (spec->is_real() ? "demlab::spec" : "stand-in")
              << (cat.active_user_count() == 0 ? " auth=quickstart(local)" : " auth=bearer")
              << std::endl;

    int sig = 0;
    sigwait(&sigs, &sig);
    // Drain: refuse submissions (503), let running jobs checkpoint and requeue, then exit.
    std::cerr << "demlabd: signal " << sig << ", draining" << std::endl;
    svc.draining = true;
    pool.drain();
    pool.join();
    server.stop();
    std::filesystem::remove(cfg.data_dir / "demlabd.port", ec);
    std::cerr << "demlabd: stopped" << std::endl;
    return 0;
}

}  // namespace demlab::server
