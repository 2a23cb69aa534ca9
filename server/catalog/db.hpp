#pragma once
// Thin RAII wrapper over one SQLite connection and its prepared statements. Errors throw
// DbError carrying the SQLite result code (never shown to HTTP clients verbatim).

#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <unordered_map>

struct sqlite3;
struct sqlite3_stmt;

namespace demlab::server::catalog {

class DbError : public std::runtime_error {
  public:
    DbError(int rc, const std::string& what) : std::runtime_error(what), rc_(rc) {}
    int rc() const { return rc_; }

  private:
    int rc_;
};

class Stmt;

/// One connection. Not thread-safe: each thread uses its own (the writer owns the only
/// writing connection; readers borrow read-only ones from ReadPool).
class Db {
  public:
    enum class Mode { read_write, read_only };
    Db(const std::filesystem::path& file, Mode mode, int busy_timeout_ms,
       const std::string& synchronous = "FULL");
    ~Db();
    Db(const Db&) = delete;
    Db& operator=(const Db&) = delete;

    void exec(const std::string& sql);
    /// A statement for `sql`, compiled once per connection: a finished Stmt hands its compiled
    /// form back (reset, bindings cleared) for the next prepare() of the same text. Compiling
    /// the submit path's statements cost more than running them.
    Stmt prepare(std::string_view sql);
    std::int64_t changes() const;
    sqlite3* raw() { return db_; }

  private:
    friend class Stmt;
    void give_back(std::string_view sql, sqlite3_stmt* st);

    sqlite3* db_ = nullptr;
    // Idle compiled statements by SQL text; at most one per text (a second concurrent use of
    // the same text, e.g. nested loops, compiles its own and finalizes it when done).
    std::unordered_map<std::string, sqlite3_stmt*> idle_;
};

/// A prepared statement: bind 1-based parameters, step, read columns.
class Stmt {
  public:
    /// An uncached statement on a bare connection (backup and restore open their own).
    Stmt(sqlite3* db, std::string_view sql);
    ~Stmt();
    Stmt(Stmt&& o) noexcept : owner_(o.owner_), db_(o.db_), st_(o.st_) { o.st_ = nullptr; }
    Stmt(const Stmt&) = delete;

    Stmt& bind(int i, std::int64_t v);
    Stmt& bind(int i, int v) { return bind(i, static_cast<std::int64_t>(v)); }
    Stmt& bind(int i, double v);
    Stmt& bind(int i, std::string_view v);
    Stmt& bind(int i, const std::string& v) { return bind(i, std::string_view(v)); }
    Stmt& bind(int i, const char* v) { return bind(i, std::string_view(v)); }
    Stmt& bind_null(int i);
    template <class T>
    Stmt& bind(int i, const std::optional<T>& v) {
        return v ? bind(i, *v) : bind_null(i);
    }

    /// True while a row is available.
    bool step();
    /// Steps to completion (for statements that return no rows).
    void run();
    void reset();

    bool is_null(int col) const;
    std::int64_t i64(int col) const;
    double f64(int col) const;
    std::string text(int col) const;
    std::optional<std::int64_t> opt_i64(int col) const;
    std::optional<double> opt_f64(int col) const;
    std::optional<std::string> opt_text(int col) const;

  private:
    friend class Db;
    Stmt(Db& owner, sqlite3_stmt* st) : owner_(&owner), db_(owner.db_), st_(st) {}

    Db* owner_ = nullptr;  // null: finalized when done rather than handed back
    sqlite3* db_;
    sqlite3_stmt* st_ = nullptr;
};

}  // namespace demlab::server::catalog
