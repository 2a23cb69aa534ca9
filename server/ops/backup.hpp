#pragma once
// `demlabd backup` and `demlabd restore`.
//
// backup: a consistent copy of a (possibly live) data directory: the catalog through SQLite's
// online backup API (one read transaction, so the copy is one committed state; the daemon keeps
// writing meanwhile), then the payload of every finished (succeeded, not purged) result in that
// copy, each hashed while copied and cross-checked against the SHA-256 and size the catalog
// holds, and finally manifest.json listing every file with its size and SHA-256. The manifest
// is written last: a directory without one is an unfinished backup.
//
// restore: verifies the manifest (every file present, sizes and SHA-256s equal, no path outside
// the backup) and that the catalog copy agrees with it, and only then copies into a new or
// empty data directory, re-hashing while copying.

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace demlab::server::ops {

/// Backup or restore could not be done; what() names the file and the reason.
class OpsError : public std::runtime_error {
  public:
    using std::runtime_error::runtime_error;
};

struct BackupReport {
    int schema_version = 0;
    int payloads = 0;                   ///< payload files copied
    std::uint64_t bytes = 0;            ///< bytes copied (catalog included)
    int purged_meanwhile = 0;           ///< payloads retention deleted while the backup ran
    std::vector<std::string> problems;  ///< payloads left out (missing or not matching)
};

/// Backs up `data_dir` into `backup_dir` (which must not exist or be empty). Throws OpsError.
BackupReport backup(const std::filesystem::path& data_dir, const std::filesystem::path& backup_dir,
                    const std::string& code_version);

struct RestoreReport {
    int schema_version = 0;
    int payloads = 0;
    std::uint64_t bytes = 0;
};

/// Verifies `backup_dir`'s manifest and restores into `data_dir` (must not exist or be empty).
/// Throws OpsError, leaving `data_dir` as it was, when anything does not verify.
RestoreReport restore(const std::filesystem::path& backup_dir,
                      const std::filesystem::path& data_dir);

/// Checks a backup without restoring it; returns the problems found (empty = verifies).
std::vector<std::string> verify_backup(const std::filesystem::path& backup_dir);

}  // namespace demlab::server::ops
