#include "catalog/db.hpp"

#include <sqlite3.h>

namespace demlab::server::catalog {

namespace {
// Bounds the cache of a connection whose queries are built from filters (GET /v1/jobs).
constexpr std::size_t k_max_idle = 256;

[[noreturn]] void fail(sqlite3* db, int rc, std::string_view what) {
    std::string msg(what);
    msg += ": ";
    msg += db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
    throw DbError(rc, msg);
}
}  // namespace

Db::Db(const std::filesystem::path& file, Mode mode, int busy_timeout_ms,
       const std::string& synchronous) {
    int flags = SQLITE_OPEN_NOMUTEX;
    flags |= mode == Mode::read_write ? (SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE)
                                      : SQLITE_OPEN_READONLY;
    int rc = sqlite3_open_v2(file.c_str(), &db_, flags, nullptr);
    if (rc != SQLITE_OK) {
        std::string msg = db_ ? sqlite3_errmsg(db_) : sqlite3_errstr(rc);
        sqlite3_close_v2(db_);
        db_ = nullptr;
        throw DbError(rc, "open catalog: " + msg);
    }
    sqlite3_busy_timeout(db_, busy_timeout_ms);
    if (mode == Mode::read_write) {
        exec("PRAGMA journal_mode=WAL");
        exec("PRAGMA synchronous=" + synchronous);
        exec("PRAGMA foreign_keys=ON");
    }
}

Db::~Db() {
    for (auto& [sql, st] : idle_) sqlite3_finalize(st);
    sqlite3_close_v2(db_);
}

void Db::exec(const std::string& sql) {
    char* err = nullptr;
    int rc = sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &err);
    if (rc != SQLITE_OK) {
        std::string msg = err ? err : sqlite3_errstr(rc);
        sqlite3_free(err);
        throw DbError(rc, "sql: " + msg);
    }
}

Stmt Db::prepare(std::string_view sql) {
    if (auto it = idle_.find(std::string(sql)); it != idle_.end()) {
        sqlite3_stmt* st = it->second;
        idle_.erase(it);
        return Stmt(*this, st);
    }
    sqlite3_stmt* st = nullptr;
    int rc = sqlite3_prepare_v2(db_, sql.data(), static_cast<int>(sql.size()), &st, nullptr);
    if (rc != SQLITE_OK) fail(db_, rc, "prepare");
    return Stmt(*this, st);
}

void Db::give_back(std::string_view sql, sqlite3_stmt* st) {
    // Reset first: an unreset statement keeps its read transaction open.
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    if (idle_.size() >= k_max_idle || !idle_.emplace(std::string(sql), st).second) {
        sqlite3_finalize(st);
    }
}

std::int64_t Db::changes() const { return sqlite3_changes(db_); }

Stmt::Stmt(sqlite3* db, std::string_view sql) : db_(db) {
    int rc = sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &st_, nullptr);
    if (rc != SQLITE_OK) fail(db, rc, "prepare");
}

Stmt::~Stmt() {
    if (!st_) return;
    if (owner_) {
        owner_->give_back(sqlite3_sql(st_), st_);
    } else {
        sqlite3_finalize(st_);
    }
}

Stmt& Stmt::bind(int i, std::int64_t v) {
    sqlite3_bind_int64(st_, i, v);
    return *this;
}
Stmt& Stmt::bind(int i, double v) {
    sqlite3_bind_double(st_, i, v);
    return *this;
}
Stmt& Stmt::bind(int i, std::string_view v) {
    sqlite3_bind_text(st_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT);
    return *this;
}
Stmt& Stmt::bind_null(int i) {
    sqlite3_bind_null(st_, i);
    return *this;
}

bool Stmt::step() {
    int rc = sqlite3_step(st_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, rc, "step");
}

void Stmt::run() {
    while (step()) {
    }
}

void Stmt::reset() {
    sqlite3_reset(st_);
    sqlite3_clear_bindings(st_);
}

bool Stmt::is_null(int col) const { return sqlite3_column_type(st_, col) == SQLITE_NULL; }
std::int64_t Stmt::i64(int col) const { return sqlite3_column_int64(st_, col); }
double Stmt::f64(int col) const { return sqlite3_column_double(st_, col); }
std::string Stmt::text(int col) const {
    auto* p = reinterpret_cast<const char*>(sqlite3_column_text(st_, col));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(st_, col)))
             : std::string();
}
std::optional<std::int64_t> Stmt::opt_i64(int col) const {
    if (is_null(col)) return std::nullopt;
    return i64(col);
}
std::optional<double> Stmt::opt_f64(int col) const {
    if (is_null(col)) return std::nullopt;
    return f64(col);
}
std::optional<std::string> Stmt::opt_text(int col) const {
    if (is_null(col)) return std::nullopt;
    return text(col);
}

}  // namespace demlab::server::catalog
