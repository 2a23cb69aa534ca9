#include "ops/backup.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "catalog/catalog_file.hpp"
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

BackupReport backup_catalog_and_payloads(const fs::path& data_dir, const fs::path& backup_dir,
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

    // 1. The catalog: exactly one committed state, even while the daemon's writer commits.
    catalog::CatalogFile::snapshot(src_file, dst_file);

    // 2. The payloads of the finished results in that copy, cross-checked with the catalog.
    json files = json::array();
    {
        catalog::CatalogFile copy(dst_file, catalog::CatalogFile::Access::read_write);
        rep.schema_version = copy.schema_version();
        if (rep.schema_version > static_cast<int>(catalog::migrations().size())) {
            throw OpsError(src_file.string() + ": catalog schema version " +
                           std::to_string(rep.schema_version) +
                           " is newer than this demlabd knows (" +
                           std::to_string(catalog::migrations().size()) +
                           "); use the demlabd that runs on it");
        }
        std::unique_ptr<catalog::CatalogFile> live;  // opened on demand: was a payload purged?
        for (const auto& row : copy.finished_payloads(false)) {
            if (!safe_relative(row.path)) {
                rep.problems.push_back("job " + row.job_id + ": payload path '" + row.path +
                                       "' is not inside the data directory; left out");
                continue;
            }
            fs::path from = data_dir / row.path, to = backup_dir / row.path;
            std::error_code ec;
            if (!fs::exists(from, ec)) {
                if (!live) {
                    live = std::make_unique<catalog::CatalogFile>(
                        src_file, catalog::CatalogFile::Access::read_only);
                }
                if (live->is_purged(row.job_id)) {
                    copy.mark_purged(row.job_id, now_ms());
                    ++rep.purged_meanwhile;
                } else {
                    copy.flag_integrity(row.job_id, now_ms());
                    rep.problems.push_back("job " + row.job_id + ": payload " + from.string() +
                                           " is missing; left out and flagged in the copy");
                }
                continue;
            }
            fs::create_directories(to.parent_path());
            Hashed h = copy_hashed(from, to);
            if (h.sha256 != row.sha256 || static_cast<std::int64_t>(h.size) != row.size) {
                fs::remove(to, ec);
                copy.flag_integrity(row.job_id, now_ms());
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

}  // namespace

BackupReport backup(const fs::path& data_dir, const fs::path& backup_dir,
                    const std::string& code_version) {
    try {
        return backup_catalog_and_payloads(data_dir, backup_dir, code_version);
    } catch (const catalog::DbError& e) {  // CatalogFile names the file in its errors
        throw OpsError(e.what());
    }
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
        catalog::CatalogFile c(cat, catalog::CatalogFile::Access::read_only);
        std::string ic = c.integrity_check();
        if (ic != "ok") return {cat.string() + ": integrity check: " + ic};
        int v = c.schema_version();
        if (v > static_cast<int>(catalog::migrations().size())) {
            return {cat.string() + ": catalog schema version " + std::to_string(v) +
                    " is newer than this demlabd knows"};
        }
        for (const auto& row : c.finished_payloads(true)) {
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

namespace {

RestoreReport restore_into(const fs::path& backup_dir, const fs::path& data_dir) {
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
        rep.schema_version = catalog::CatalogFile(data_dir / "catalog.sqlite",
                                                  catalog::CatalogFile::Access::read_only)
                                 .schema_version();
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

}  // namespace

RestoreReport restore(const fs::path& backup_dir, const fs::path& data_dir) {
    try {
        return restore_into(backup_dir, data_dir);
    } catch (const catalog::DbError& e) {
        throw OpsError(e.what());
    }
}

}  // namespace demlab::server::ops
