#include "ops/backup.hpp"

#include <fcntl.h>
#include <sqlite3.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "catalog/db.hpp"
#include "catalog/migrations.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"

namespace demlab::server::ops {

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr const char* k_format = "demlab-backup";
constexpr int k_format_version = 1;

/// Owns a raw connection (the backup API and the copy's edits need one outside Writer).
struct Conn {
    sqlite3* db = nullptr;
    Conn(const fs::path& file, int flags) {
        int rc = sqlite3_open_v2(file.c_str(), &db, flags, nullptr);
        if (rc != SQLITE_OK) {
            std::string msg = db ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
            sqlite3_close_v2(db);
            db = nullptr;
            throw OpsError(file.string() + ": cannot open: " + msg);
        }
        sqlite3_busy_timeout(db, 10000);
    }
    ~Conn() { sqlite3_close_v2(db); }
    Conn(const Conn&) = delete;
    Conn& operator=(const Conn&) = delete;
    void exec(const std::string& sql, const fs::path& file) {
        char* err = nullptr;
        if (sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err) != SQLITE_OK) {
            std::string msg = err ? err : sqlite3_errmsg(db);
            sqlite3_free(err);
            throw OpsError(file.string() + ": " + msg);
        }
    }
};

bool safe_relative(const std::string& s) {
    if (s.empty() || s.size() > 4096) return false;
    fs::path p(s);
    if (p.is_absolute()) return false;
    for (const auto& part : p) {
        if (part == ".." || part == ".") return false;
    }
    return p.lexically_normal().string() == s;
}

bool empty_or_absent(const fs::path& d) {
    std::error_code ec;
    if (!fs::exists(d, ec)) return true;
    if (!fs::is_directory(d, ec)) return false;
    return fs::directory_iterator(d, ec) == fs::directory_iterator();
}

void fsync_path(const fs::path& p, bool dir) {
    int fd = ::open(p.c_str(), (dir ? O_RDONLY | O_DIRECTORY : O_RDONLY) | O_CLOEXEC);
    if (fd < 0) return;
    ::fsync(fd);
    ::close(fd);
}

struct Hashed {
    std::uint64_t size = 0;
    std::string sha256;
};

/// Copies `from` to `to` (created, never overwritten), hashing as it goes; fsyncs `to`.
Hashed copy_hashed(const fs::path& from, const fs::path& to) {
    int in = ::open(from.c_str(), O_RDONLY | O_CLOEXEC);
    if (in < 0) throw OpsError(from.string() + ": cannot read: " + std::strerror(errno));
    int out = ::open(to.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0640);
    if (out < 0) {
        int e = errno;
        ::close(in);
        throw OpsError(to.string() + ": cannot create: " + std::strerror(e));
    }
    Sha256Stream h;
    Hashed r;
    std::vector<char> buf(1 << 20);
    for (;;) {
        ssize_t n = ::read(in, buf.data(), buf.size());
        if (n < 0) {
            int e = errno;
            ::close(in);
            ::close(out);
            throw OpsError(from.string() + ": read failed: " + std::strerror(e));
        }
        if (n == 0) break;
        h.update(buf.data(), static_cast<std::size_t>(n));
        r.size += static_cast<std::uint64_t>(n);
        for (ssize_t off = 0; off < n;) {
            ssize_t w = ::write(out, buf.data() + off, static_cast<std::size_t>(n - off));
            if (w <= 0) {
                int e = errno;
                ::close(in);
                ::close(out);
                throw OpsError(to.string() + ": write failed: " + std::strerror(e));
            }
            off += w;
        }
    }
    ::close(in);
    if (::fsync(out) != 0 || ::close(out) != 0) {
        throw OpsError(to.string() + ": fsync failed: " + std::strerror(errno));
    }
    r.sha256 = h.final_hex();
    return r;
}

Hashed hash_file(const fs::path& p) {
    Hashed r;
    r.size = fs::file_size(p);
    r.sha256 = sha256_file_hex(p);
    return r;
}

int read_schema_version(sqlite3* db) {
    catalog::Stmt s(db, "SELECT version FROM schema_version LIMIT 1");
    return s.step() ? static_cast<int>(s.i64(0)) : 0;
}

struct PayloadRow {
    std::string job_id, path, sha256;
    std::int64_t size = 0;
};

/// Succeeded, unpurged results whose payload the catalog vouches for.
std::vector<PayloadRow> finished_payloads(sqlite3* db, int version, bool skip_flagged) {
    std::string sql =
        "SELECT r.job_id, r.payload_path, r.payload_size, r.payload_sha256 FROM results r JOIN "
        "jobs j ON j.id=r.job_id WHERE j.state='succeeded'";
    if (version >= 2) sql += " AND j.purged_at IS NULL";
    if (skip_flagged) sql += " AND j.integrity_flag=0";
    sql += " ORDER BY r.job_id";
    catalog::Stmt s(db, sql);
    std::vector<PayloadRow> out;
    while (s.step()) out.push_back({s.text(0), s.text(1), s.text(3), s.i64(2)});
    return out;
}

std::string integrity_check(sqlite3* db) {
    catalog::Stmt s(db, "PRAGMA integrity_check");
    return s.step() ? s.text(0) : "no answer";
}

}  // namespace

BackupReport backup(const fs::path& data_dir, const fs::path& backup_dir,
                    const std::string& code_version) {
    BackupReport rep;
    const fs::path src_file = data_dir / "catalog.sqlite";
    if (!fs::exists(src_file)) {
        throw OpsError(src_file.string() +
                       ": no catalog there (is --data the daemon's data "
                       "directory?)");
    }
    if (!empty_or_absent(backup_dir)) {
        throw OpsError(backup_dir.string() +
                       ": not empty; back up into a new or empty directory (a backup never "
                       "overwrites another)");
    }
    fs::create_directories(backup_dir / "payloads");
    const fs::path dst_file = backup_dir / "catalog.sqlite";

    // 1. The catalog: one backup step over the whole database runs in a single read
    //    transaction of the source, so the copy is exactly one committed state even while the
    //    daemon's writer commits (WAL readers do not block the writer, nor it them).
    {
        int flags =
            ::access(src_file.c_str(), W_OK) == 0 ? SQLITE_OPEN_READWRITE : SQLITE_OPEN_READONLY;
        Conn src(src_file, flags);
        Conn dst(dst_file, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE);
        sqlite3_backup* b = sqlite3_backup_init(dst.db, "main", src.db, "main");
        if (!b) throw OpsError(dst_file.string() + ": " + sqlite3_errmsg(dst.db));
        int rc;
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
            throw OpsError(src_file.string() + ": online backup failed: " + sqlite3_errstr(rc));
        }
        // The copy stands alone: one file, no -wal beside it.
        dst.exec("PRAGMA journal_mode=DELETE", dst_file);
        std::string ic = integrity_check(dst.db);
        if (ic != "ok") throw OpsError(dst_file.string() + ": integrity check: " + ic);
    }

    // 2. The payloads of the finished results in that copy, cross-checked with the catalog.
    json files = json::array();
    {
        Conn copy(dst_file, SQLITE_OPEN_READWRITE);
        rep.schema_version = read_schema_version(copy.db);
        if (rep.schema_version > static_cast<int>(catalog::migrations().size())) {
            throw OpsError(src_file.string() + ": catalog schema version " +
                           std::to_string(rep.schema_version) +
                           " is newer than this demlabd knows (" +
                           std::to_string(catalog::migrations().size()) +
                           "); use the demlabd that runs on it");
        }
        std::unique_ptr<Conn> live;  // opened on demand: was a missing payload purged?
        for (const auto& row : finished_payloads(copy.db, rep.schema_version, false)) {
            if (!safe_relative(row.path)) {
                rep.problems.push_back("job " + row.job_id + ": payload path '" + row.path +
                                       "' is not inside the data directory; left out");
                continue;
            }
            fs::path from = data_dir / row.path, to = backup_dir / row.path;
            std::error_code ec;
            if (!fs::exists(from, ec)) {
                if (!live) live = std::make_unique<Conn>(src_file, SQLITE_OPEN_READONLY);
                bool purged = false;
                if (rep.schema_version >= 2) {
                    catalog::Stmt s(live->db, "SELECT purged_at FROM jobs WHERE id=?");
                    s.bind(1, row.job_id);
                    purged = s.step() && !s.is_null(0);
                }
                catalog::Stmt u(copy.db, purged ? "UPDATE jobs SET purged_at=? WHERE id=?"
                                                : "UPDATE jobs SET integrity_flag=1, "
                                                  "updated_at=? WHERE id=?");
                u.bind(1, now_ms()).bind(2, row.job_id).run();
                if (purged) {
                    ++rep.purged_meanwhile;
                } else {
                    rep.problems.push_back("job " + row.job_id + ": payload " + from.string() +
                                           " is missing; left out and flagged in the copy");
                }
                continue;
            }
            fs::create_directories(to.parent_path());
            Hashed h = copy_hashed(from, to);
            if (h.sha256 != row.sha256 || static_cast<std::int64_t>(h.size) != row.size) {
                fs::remove(to, ec);
                catalog::Stmt u(copy.db, "UPDATE jobs SET integrity_flag=1 WHERE id=?");
                u.bind(1, row.job_id).run();
                rep.problems.push_back("job " + row.job_id + ": payload " + from.string() +
                                       " has SHA-256 " + h.sha256 + " (" + std::to_string(h.size) +
                                       " bytes) but the catalog says " + row.sha256 + " (" +
                                       std::to_string(row.size) +
                                       " bytes); left out and flagged in the copy");
                continue;
            }
            files.push_back({{"path", row.path},
                             {"size", h.size},
                             {"sha256", h.sha256},
                             {"job_id", row.job_id}});
            rep.bytes += h.size;
            ++rep.payloads;
        }
    }

    // 3. The manifest, last: catalog first in the list, then payloads.
    Hashed cat = hash_file(dst_file);
    fsync_path(dst_file, false);
    rep.bytes += cat.size;
    files.insert(files.begin(),
                 json{{"path", "catalog.sqlite"}, {"size", cat.size}, {"sha256", cat.sha256}});
    json manifest = {{"format", k_format},
                     {"format_version", k_format_version},
                     {"created_at", rfc3339(now_ms())},
                     {"code_version", code_version},
                     {"source", fs::absolute(data_dir).lexically_normal().string()},
                     {"catalog_schema_version", rep.schema_version},
                     {"payloads", rep.payloads},
                     {"files", files},
                     {"problems", rep.problems}};
    fs::path tmp = backup_dir / "manifest.json.tmp";
    {
        std::ofstream out(tmp, std::ios::trunc);
        out << manifest.dump(2) << "\n";
        if (!out) throw OpsError(tmp.string() + ": write failed");
    }
    fsync_path(tmp, false);
    fs::rename(tmp, backup_dir / "manifest.json");
    fsync_path(backup_dir / "payloads", true);
    fsync_path(backup_dir, true);
    return rep;
}

namespace {

struct Entry {
    std::string path, sha256;
    std::uint64_t size = 0;
};

/// Reads and checks the manifest; throws OpsError naming the problem.
std::vector<Entry> read_manifest(const fs::path& backup_dir) {
    fs::path mf = backup_dir / "manifest.json";
    std::ifstream in(mf);
    if (!in) {
        throw OpsError(mf.string() +
                       ": missing; not a demlab backup, or the backup did not finish");
    }
    json m = json::parse(in, nullptr, false);
    if (m.is_discarded() || !m.is_object()) throw OpsError(mf.string() + ": not valid JSON");
    if (m.value("format", "") != k_format || !m.contains("format_version") ||
        !m["format_version"].is_number_integer() || m["format_version"] != k_format_version) {
        throw OpsError(mf.string() + ": 'format' must be \"" + k_format +
                       "\" and 'format_version' " + std::to_string(k_format_version));
    }
    if (!m.contains("files") || !m["files"].is_array()) {
        throw OpsError(mf.string() + ": 'files' must be an array");
    }
    std::vector<Entry> out;
    std::set<std::string> seen;
    for (std::size_t i = 0; i < m["files"].size(); ++i) {
        const json& f = m["files"][i];
        std::string where = mf.string() + ": files[" + std::to_string(i) + "]";
        if (!f.is_object() || !f.contains("path") || !f["path"].is_string() ||
            !f.contains("size") || !f["size"].is_number_unsigned() || !f.contains("sha256") ||
            !f["sha256"].is_string()) {
            throw OpsError(where + ": needs 'path' (string), 'size' (unsigned) and 'sha256'");
        }
        Entry e{f["path"], f["sha256"], f["size"]};
        if (!safe_relative(e.path) || e.path == "manifest.json") {
            throw OpsError(where + ": path '" + e.path +
                           "' is not a plain relative path inside the backup");
        }
        if (!seen.insert(e.path).second) throw OpsError(where + ": '" + e.path + "' repeated");
        out.push_back(e);
    }
    if (!seen.count("catalog.sqlite")) {
        throw OpsError(mf.string() + ": does not list catalog.sqlite");
    }
    return out;
}

}  // namespace

std::vector<std::string> verify_backup(const fs::path& backup_dir) {
    std::vector<std::string> problems;
    std::vector<Entry> entries;
    try {
        entries = read_manifest(backup_dir);
    } catch (const OpsError& e) {
        return {e.what()};
    }
    std::map<std::string, std::string> sha_of;
    for (const auto& e : entries) {
        fs::path p = backup_dir / e.path;
        std::error_code ec;
        if (!fs::is_regular_file(p, ec)) {
            problems.push_back(p.string() + ": listed in manifest.json but missing");
            continue;
        }
        Hashed h = hash_file(p);
        if (h.size != e.size) {
            problems.push_back(p.string() + ": " + std::to_string(h.size) +
                               " bytes, manifest.json says " + std::to_string(e.size));
        } else if (h.sha256 != e.sha256) {
            problems.push_back(p.string() + ": SHA-256 " + h.sha256 + ", manifest.json says " +
                               e.sha256);
        }
        sha_of[e.path] = e.sha256;
    }
    if (!problems.empty()) return problems;
    // The catalog copy must agree: every finished result's payload is listed with its hash.
    fs::path cat = backup_dir / "catalog.sqlite";
    try {
        Conn c(cat, SQLITE_OPEN_READONLY);
        std::string ic = integrity_check(c.db);
        if (ic != "ok") return {cat.string() + ": integrity check: " + ic};
        int v = read_schema_version(c.db);
        if (v > static_cast<int>(catalog::migrations().size())) {
            return {cat.string() + ": catalog schema version " + std::to_string(v) +
                    " is newer than this demlabd knows"};
        }
        for (const auto& row : finished_payloads(c.db, v, true)) {
            auto it = sha_of.find(row.path);
            if (it == sha_of.end()) {
                problems.push_back(cat.string() + ": job " + row.job_id + "'s payload " + row.path +
                                   " is not in manifest.json");
            } else if (it->second != row.sha256) {
                problems.push_back(cat.string() + ": job " + row.job_id + "'s payload " + row.path +
                                   " has SHA-256 " + row.sha256 + " in the catalog but " +
                                   it->second + " in manifest.json");
            }
        }
    } catch (const std::exception& e) {
        problems.push_back(cat.string() + ": " + e.what());
    }
    return problems;
}

RestoreReport restore(const fs::path& backup_dir, const fs::path& data_dir) {
    auto problems = verify_backup(backup_dir);
    if (!problems.empty()) {
        std::string msg = "backup " + backup_dir.string() + " does not verify; nothing restored:";
        for (const auto& p : problems) msg += "\n  " + p;
        throw OpsError(msg);
    }
    if (!empty_or_absent(data_dir)) {
        throw OpsError(data_dir.string() +
                       ": not empty; restore only into a new or empty data directory (move the "
                       "old one aside first)");
    }
    auto entries = read_manifest(backup_dir);
    bool created = !fs::exists(data_dir);
    RestoreReport rep;
    try {
        fs::create_directories(data_dir / "payloads");
        fs::create_directories(data_dir / "checkpoints");
        for (const auto& e : entries) {
            fs::path to = data_dir / e.path;
            fs::create_directories(to.parent_path());
            Hashed h = copy_hashed(backup_dir / e.path, to);
            if (h.sha256 != e.sha256 || h.size != e.size) {  // changed since verification
                throw OpsError((backup_dir / e.path).string() +
                               ": changed while being restored (SHA-256 " + h.sha256 +
                               ", manifest.json says " + e.sha256 + ")");
            }
            rep.bytes += h.size;
            if (e.path != "catalog.sqlite") ++rep.payloads;
        }
        fsync_path(data_dir / "payloads", true);
        fsync_path(data_dir, true);
        Conn c(data_dir / "catalog.sqlite", SQLITE_OPEN_READONLY);
        rep.schema_version = read_schema_version(c.db);
    } catch (...) {
        std::error_code ec;
        if (created) {
            fs::remove_all(data_dir, ec);
        } else {
            for (const auto& d : fs::directory_iterator(data_dir, ec)) fs::remove_all(d, ec);
        }
        throw;
    }
    return rep;
}

}  // namespace demlab::server::ops
