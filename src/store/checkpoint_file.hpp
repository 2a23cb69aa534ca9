#pragma once
// The checkpoint file (`payload.h5.ckpt`): not HDF5 but a small framed binary file, replaced
// atomically at every checkpoint. Its `state` is an opaque blob owned by the runner; this module
// only frames it and detects torn or corrupt files. Format: docs/payload-format.md.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace demlab::store {

/// Version of the checkpoint frame written by save_checkpoint (not of the runner's state).
inline constexpr std::uint32_t kCheckpointFrameVersion = 1;

struct CheckpointFile {
    std::uint32_t version = 0;                       ///< runner's state-format version
    std::string spec_hash;                           ///< spec the state belongs to
    std::map<std::string, std::int64_t> row_counts;  ///< PayloadWriter::row_counts() at flush
    std::vector<std::byte> state;                    ///< runner's opaque state

    bool operator==(const CheckpointFile&) const = default;
};

/// Serialises (with magic, frame version, length and CRC-32) and replaces `path` atomically.
void save_checkpoint(const std::filesystem::path& path, const CheckpointFile& checkpoint);

/// nullopt when `path` does not exist. Throws Error(codes::checkpoint_corrupt) when the file is
/// torn, truncated, has a bad magic / CRC / frame version, or trailing bytes; Error(codes::io) when
/// it exists but cannot be read.
std::optional<CheckpointFile> load_checkpoint(const std::filesystem::path& path);

/// The frame as bytes, and back (exposed for tests and for callers that store it elsewhere).
std::vector<std::byte> encode_checkpoint(const CheckpointFile& checkpoint);
/// `source` names the data in error messages.
CheckpointFile decode_checkpoint(const std::vector<std::byte>& bytes, const std::string& source);

/// CRC-32 (IEEE 802.3, as zlib's crc32) of `data`.
std::uint32_t crc32(const std::byte* data, std::size_t size);

}  // namespace demlab::store
