#pragma once
// Whole-file writes that are atomic with respect to crashes: a reader sees either the old file or
// the complete new one, never a torn mix (write to a temporary in the same directory, fsync,
// rename over the target, fsync the directory).

#include <cstddef>
#include <filesystem>
#include <span>
#include <vector>

namespace demlab::store {

/// Replaces `path` with `data` atomically. Throws Error(codes::io) naming the path and errno text.
void write_file_atomically(const std::filesystem::path& path, std::span<const std::byte> data);

/// Replaces `to` with a copy of `from` atomically (a kill leaves `to` as it was, or the whole
/// copy). Throws Error(codes::io).
void copy_file_atomically(const std::filesystem::path& from, const std::filesystem::path& to);

/// Reads the whole file. Throws Error(codes::io) when it cannot be opened or read.
std::vector<std::byte> read_file(const std::filesystem::path& path);

/// fsync of an existing regular file. Throws Error(codes::io).
void fsync_file(const std::filesystem::path& path);

/// fsync of a directory, so that a rename or create inside it is durable. Throws Error(codes::io).
void fsync_directory(const std::filesystem::path& dir);

/// create_directories(dir), then fsync of the parent of `dir` and of each directory it created,
/// so that their entries survive a power loss: an fsync inside a new directory (a rename into
/// it) makes its contents durable, not the directory's own entry. `dir`'s parent is synced even
/// when `dir` existed, in case its creator (an earlier process) did not sync it; that sync is
/// skipped where the parent cannot be opened or synced (it only repairs another's omission).
/// Throws Error(codes::io) or std::filesystem::filesystem_error.
void create_directories_durably(const std::filesystem::path& dir);

/// rename(2) `from` to `to` (same file system), then fsync of `to`'s directory.
void rename_durably(const std::filesystem::path& from, const std::filesystem::path& to);

/// Removes the temporaries (`<target>.tmp.<pid>.<n>`) that atomic writes killed before their
/// rename left in `dir`, where provably stale: not this process's, no process `pid` alive on
/// this host, and last modified before `before` (a writer on another host, where the pid says
/// nothing, is covered by a `before` well in the past). Returns the paths removed.
std::vector<std::filesystem::path> remove_stale_temporaries(const std::filesystem::path& dir,
                                                            std::filesystem::file_time_type before);

}  // namespace demlab::store
