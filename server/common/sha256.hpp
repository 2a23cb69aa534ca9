#pragma once
// SHA-256 for the service (token hashes, payload digests, cursor MACs). Forwards to
// demlab::spec's implementation when that module is built; otherwise uses a local one so the
// daemon builds on its own (see common/sha256.cpp).

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

namespace demlab::server {

/// Lower-case hex SHA-256 of `data`.
std::string sha256_hex(std::string_view data);

/// Streaming SHA-256 (update any number of times, then final_hex once).
class Sha256Stream {
  public:
    Sha256Stream();
    ~Sha256Stream();
    Sha256Stream(const Sha256Stream&) = delete;
    Sha256Stream& operator=(const Sha256Stream&) = delete;
    void update(const void* data, std::size_t size);
    std::string final_hex();

  private:
    struct impl;
    std::unique_ptr<impl> impl_;
};

/// SHA-256 of a whole file, read in 1 MiB blocks. Throws std::runtime_error if unreadable.
std::string sha256_file_hex(const std::filesystem::path& path);

}  // namespace demlab::server
