#pragma once
// SHA-256 (FIPS 180-4), used for spec hashes and payload file checksums.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

namespace demlab::spec {

/// Streaming SHA-256: update() any number of times, then final() once. After final() the object
/// is reset and can hash a new message.
class Sha256 {
  public:
    Sha256();
    /// Appends bytes to the message.
    void update(const void* data, std::size_t size);
    void update(std::string_view bytes) { update(bytes.data(), bytes.size()); }
    /// Finishes the message and returns the 32-byte digest; resets the state.
    std::array<std::uint8_t, 32> final();
    /// Finishes the message and returns the digest as 64 lower-case hex characters; resets.
    std::string final_hex();

  private:
    void reset();
    void compress(const std::uint8_t* block);

    std::array<std::uint32_t, 8> h_{};
    std::array<std::uint8_t, 64> buffer_{};
    std::size_t buffered_ = 0;       ///< bytes waiting in buffer_
    std::uint64_t total_bytes_ = 0;  ///< message length so far
};

/// SHA-256 of bytes as 64 lower-case hex characters.
std::string sha256_hex(std::string_view bytes);

/// SHA-256 of a whole file, read in 1 MiB blocks. Throws std::runtime_error naming the file if
/// it cannot be read.
std::string sha256_file_hex(const std::filesystem::path& path);

/// Lower-case hex of a digest.
std::string to_hex(const std::array<std::uint8_t, 32>& digest);

}  // namespace demlab::spec
