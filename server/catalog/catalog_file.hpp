#pragma once
// A catalog file opened on its own, outside a daemon's Writer: what backup, verification and
// restore need (an online copy, its integrity, its finished payloads, and the marks a copy gets
// for payloads that could not be copied). The SQL stays in catalog/; ops/ sees only this.
// Errors throw DbError, its message starting with the file's path.

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

struct sqlite3;

namespace demlab::server::catalog {

/// A succeeded, unpurged result whose payload the catalog vouches for.
struct FinishedPayload {
    std::string job_id, path, sha256;
    std::int64_t size = 0;
};

class CatalogFile {
  public:
    enum class Access { read_only, read_write };
    /// Opens an existing catalog file (never creates one).
    CatalogFile(const std::filesystem::path& file, Access access);
    ~CatalogFile();
    CatalogFile(const CatalogFile&) = delete;
    CatalogFile& operator=(const CatalogFile&) = delete;

    /// Copies the catalog at `from` into the new file `to` as exactly one committed state, even
    /// while a daemon's writer commits (one backup step runs in a single read transaction of the
    /// source; WAL readers and the writer do not block each other). The copy stands alone: one
    /// file, no -wal beside it, and it passes SQLite's integrity check.
    static void snapshot(const std::filesystem::path& from, const std::filesystem::path& to);

    /// The schema version the migrations left (0 when its table is empty).
    int schema_version();
    /// "ok", or SQLite's first complaint.
    std::string integrity_check();
    /// Succeeded results with their payloads (unpurged from schema version 2; without jobs
    /// flagged for integrity when `skip_flagged`), by job id.
    std::vector<FinishedPayload> finished_payloads(bool skip_flagged);
    /// True when retention purged the job (schema version 2 on; false before).
    bool is_purged(const std::string& job_id);
    /// Marks a job purged at `at_ms` (a payload retention removed while a copy was made).
    void mark_purged(const std::string& job_id, std::int64_t at_ms);
    /// Flags a job whose payload is missing or differs from its recorded SHA-256.
    void flag_integrity(const std::string& job_id, std::int64_t at_ms);

  private:
    // Runs `f`, naming the file in a DbError it throws.
    template <class F>
    auto named(F&& f);

    std::filesystem::path file_;
    sqlite3* raw_ = nullptr;
};

}  // namespace demlab::server::catalog
