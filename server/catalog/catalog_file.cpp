#include "catalog/catalog_file.hpp"

#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <thread>
#include <utility>

#include "catalog/db.hpp"

namespace demlab::server::catalog {

namespace fs = std::filesystem;

namespace {

// A bare connection: not a Db, whose read-write mode would turn a standalone copy back to WAL.
struct Connection {
    sqlite3* db = nullptr;
    Connection(const fs::path& file, int flags) {
        int rc = sqlite3_open_v2(file.c_str(), &db, flags, nullptr);
        if (rc != SQLITE_OK) {
            std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
            sqlite3_close_v2(db);
            db = nullptr;
            throw DbError(rc, file.string() + ": cannot open: " + msg);
        }
        sqlite3_busy_timeout(db, 10000);
    }
    ~Connection() { sqlite3_close_v2(db); }
    Connection(const Connection&) = delete;
    Connection& operator=(const Connection&) = delete;
    sqlite3* release() { return std::exchange(db, nullptr); }
};

int flags_of(CatalogFile::Access a) {
    return a == CatalogFile::Access::read_only ? SQLITE_OPEN_READONLY : SQLITE_OPEN_READWRITE;
}

}  // namespace

template <class F>
auto CatalogFile::named(F&& f) {
    try {
        return f();
    } catch (const DbError& e) {
        throw DbError(e.rc(), file_.string() + ": " + e.what());
    }
}

CatalogFile::CatalogFile(const fs::path& file, Access access) : file_(file) {
    Connection c(file, flags_of(access));
    raw_ = c.release();
}

CatalogFile::~CatalogFile() { sqlite3_close_v2(raw_); }

void CatalogFile::snapshot(const fs::path& from, const fs::path& to) {
    // Read-write where allowed: a read-only connection to a WAL database needs its -shm.
    const int src_flags =
        ::access(from.c_str(), W_OK) == 0 ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY;
    Connection src(from, src_flags);
    Connection dst(to, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
    sqlite3_backup* b = sqlite3_backup_init(dst.db, "main", src.db, "main");
    if (!b) throw DbError(sqlite3_errcode(dst.db), to.string() + ": " + sqlite3_errmsg(dst.db));
    int rc = SQLITE_OK;
    for (int tries = 0;; ++tries) {
        rc = sqlite3_backup_step(b, -1);
        if ((rc == SQLITE_BUSY || rc == SQLITE_LOCKED) && tries < 200) {
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
            continue;
        }
        break;
    }
    sqlite3_backup_finish(b);
    if (rc != SQLITE_DONE) {
        throw DbError(rc, from.string() + ": online backup failed: " + sqlite3_errstr(rc));
    }
    char* err = nullptr;
    if (sqlite3_exec(dst.db, "PRAGMA journal_mode=DELETE", nullptr, nullptr, &err) != SQLITE_OK) {
        std::string msg = err ? err : sqlite3_errmsg(dst.db);
        sqlite3_free(err);
        throw DbError(SQLITE_ERROR, to.string() + ": " + msg);
    }
    Stmt check(dst.db, "PRAGMA integrity_check");
    const std::string ic = check.step() ? check.text(0) : "no answer";
    if (ic != "ok") throw DbError(SQLITE_CORRUPT, to.string() + ": integrity check: " + ic);
}

int CatalogFile::schema_version() {
    return named([&] {
        Stmt s(raw_, "SELECT version FROM schema_version LIMIT 1");
        return s.step() ? static_cast<int>(s.i64(0)) : 0;
    });
}

std::string CatalogFile::integrity_check() {
    return named([&] {
        Stmt s(raw_, "PRAGMA integrity_check");
        return s.step() ? s.text(0) : "no answer";
    });
}

std::vector<FinishedPayload> CatalogFile::finished_payloads(bool skip_flagged) {
    const int version = schema_version();
    return named([&] {
        std::string sql =
            "SELECT r.job_id, r.payload_path, r.payload_size, r.payload_sha256 FROM results r JOIN "
            "jobs j ON j.id=r.job_id WHERE j.state='succeeded'";
        if (version >= 2) sql += " AND j.purged_at IS NULL";
        if (skip_flagged) sql += " AND j.integrity_flag=0";
        sql += " ORDER BY r.job_id";
        Stmt s(raw_, sql);
        std::vector<FinishedPayload> out;
        while (s.step()) out.push_back({s.text(0), s.text(1), s.text(3), s.i64(2)});
        return out;
    });
}

bool CatalogFile::is_purged(const std::string& job_id) {
    if (schema_version() < 2) return false;
    return named([&] {
        Stmt s(raw_, "SELECT purged_at FROM jobs WHERE id=?");
        s.bind(1, job_id);
        return s.step() && !s.is_null(0);
    });
}

void CatalogFile::mark_purged(const std::string& job_id, std::int64_t at_ms) {
    return named([&] {
        Stmt(raw_, "UPDATE jobs SET purged_at=?, revision=revision+1 WHERE id=?")
            .bind(1, at_ms)
            .bind(2, job_id)
            .run();
    });
}

void CatalogFile::flag_integrity(const std::string& job_id, std::int64_t at_ms) {
    return named([&] {
        Stmt(raw_, "UPDATE jobs SET integrity_flag=1, updated_at=?, revision=revision+1 WHERE id=?")
            .bind(1, at_ms)
            .bind(2, job_id)
            .run();
    });
}

}  // namespace demlab::server::catalog
