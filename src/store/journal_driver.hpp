#pragma once
// The HDF5 file driver of every payload (internal to the module): POSIX I/O like HDF5's sec2
// driver, except that a write onto bytes the file already held at its last commit does not reach
// the file at once. Such writes (the superblock, object headers, chunk indexes: what a flush
// rewrites in place) wait in memory; commit_journal() writes them, and the new end of file, to
// `<file>.journal` (CRC-checked, fsynced) and only then into the file. Writes past the committed
// end go straight to the file: the committed state refers to none of those bytes.
//
// So at every instant the file on disk is its last committed state (plus bytes nothing refers to)
// or, once a journal is complete, that journal replays it to the next one: a kill (or a power
// loss, as far as fsync is honoured) inside a flush no longer tears the file. recover_journal()
// does the replay; PayloadWriter::reopen() calls it first. docs/payload-format.md, crash safety.
//
// Callers hold Hdf5Lock for every call.

#include <hdf5.h>

#include <filesystem>

#include "store/hdf5_handle.hpp"

namespace demlab::store::detail {

/// Sets the journalled driver on a file access property list.
void set_journal_driver(hid_t fapl, const Hdf5Context& ctx);

/// Makes what the file's writes since the last commit describe its committed state: fsyncs the
/// bytes written past the committed end, then (when in-place writes wait) the journal, applies
/// it, fsyncs the file and removes the journal. A file opened read-only: nothing to do. After a
/// write error since the last commit the waiting writes are dropped (the file stays at its last
/// commit) and Error(io) is thrown. Closing the file commits too.
void commit_journal(hid_t file, const Hdf5Context& ctx);

/// `<file>.journal`.
std::filesystem::path journal_path_for(const std::filesystem::path& file);

/// Brings `file` to its last committed state after a kill: a complete journal is applied again
/// (the kill came after its commit point: applying it twice is harmless) and removed; a torn one
/// (the kill came before: the file was not touched yet) is removed. Returns whether one was
/// applied. Throws Error(io) when the file cannot be written.
bool recover_journal(const std::filesystem::path& file);

}  // namespace demlab::store::detail
