#include "store/checkpoint_file.hpp"

#include <array>
#include <cstring>
#include <system_error>

#include "store/atomic_file.hpp"
#include "store/error.hpp"

namespace demlab::store {
namespace {

constexpr char kMagic[8] = {'D', 'M', 'L', 'B', 'C', 'K', 'P', 'T'};
constexpr std::size_t kHeaderSize = 8 + 4 + 8;  // magic, frame version, body length
constexpr std::size_t kTrailerSize = 4;         // CRC-32 of header + body

constexpr std::array<std::uint32_t, 256> make_crc_table() {
    std::array<std::uint32_t, 256> table{};
    for (std::uint32_t i = 0; i < 256; ++i) {
        std::uint32_t c = i;
        for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
        table[i] = c;
    }
    return table;
}
constexpr auto kCrcTable = make_crc_table();

// Little-endian encoder.
class Out {
  public:
    void u32(std::uint32_t v) { put(v, 4); }
    void u64(std::uint64_t v) { put(v, 8); }
    void bytes(const void* p, std::size_t n) {
        const auto* b = static_cast<const std::byte*>(p);
        buf_.insert(buf_.end(), b, b + n);
    }
    std::vector<std::byte>& buffer() { return buf_; }

  private:
    void put(std::uint64_t v, int n) {
        for (int i = 0; i < n; ++i) buf_.push_back(static_cast<std::byte>((v >> (8 * i)) & 0xFF));
    }
    std::vector<std::byte> buf_;
};

// Little-endian decoder that reports every overrun as a corrupt checkpoint.
class In {
  public:
    In(const std::byte* p, std::size_t n, const std::string& source)
        : p_(p), n_(n), source_(source) {}
    std::uint64_t get(int width, const char* field) {
        need(static_cast<std::size_t>(width), field);
        std::uint64_t v = 0;
        for (int i = 0; i < width; ++i)
            v |= std::uint64_t(std::to_integer<std::uint8_t>(p_[i])) << (8 * i);
        advance(static_cast<std::size_t>(width));
        return v;
    }
    std::string string(std::size_t len, const char* field) {
        need(len, field);
        std::string s(reinterpret_cast<const char*>(p_), len);
        advance(len);
        return s;
    }
    std::vector<std::byte> blob(std::size_t len, const char* field) {
        need(len, field);
        std::vector<std::byte> b(p_, p_ + len);
        advance(len);
        return b;
    }
    bool at_end() const { return n_ == 0; }

  private:
    void need(std::size_t len, const char* field) {
        if (len > n_) {
            throw Error(codes::checkpoint_corrupt,
                        "checkpoint " + source_ + " is corrupt: field '" + field + "' overruns");
        }
    }
    void advance(std::size_t len) {
        p_ += len;
        n_ -= len;
    }
    const std::byte* p_;
    std::size_t n_;
    const std::string& source_;
};

[[noreturn]] void corrupt(const std::string& source, const std::string& why) {
    throw Error(codes::checkpoint_corrupt, "checkpoint " + source + " is corrupt or torn: " + why +
                                               " (discard it and restart the run)");
}

}  // namespace

std::uint32_t crc32(const std::byte* data, std::size_t size) {
    std::uint32_t c = 0xFFFFFFFFu;
    for (std::size_t i = 0; i < size; ++i) {
        c = kCrcTable[(c ^ std::to_integer<std::uint32_t>(data[i])) & 0xFFu] ^ (c >> 8);
    }
    return c ^ 0xFFFFFFFFu;
}

std::vector<std::byte> encode_checkpoint(const CheckpointFile& ck) {
    Out body;
    body.u32(ck.version);
    body.u32(static_cast<std::uint32_t>(ck.spec_hash.size()));
    body.bytes(ck.spec_hash.data(), ck.spec_hash.size());
    body.u32(static_cast<std::uint32_t>(ck.row_counts.size()));
    for (const auto& [name, rows] : ck.row_counts) {
        body.u32(static_cast<std::uint32_t>(name.size()));
        body.bytes(name.data(), name.size());
        body.u64(static_cast<std::uint64_t>(rows));
    }
    body.u64(ck.state.size());
    body.bytes(ck.state.data(), ck.state.size());

    Out frame;
    frame.bytes(kMagic, sizeof kMagic);
    frame.u32(kCheckpointFrameVersion);
    frame.u64(body.buffer().size());
    frame.bytes(body.buffer().data(), body.buffer().size());
    frame.u32(crc32(frame.buffer().data(), frame.buffer().size()));
    return std::move(frame.buffer());
}

CheckpointFile decode_checkpoint(const std::vector<std::byte>& bytes, const std::string& source) {
    if (bytes.size() < kHeaderSize + kTrailerSize) {
        corrupt(source, "only " + std::to_string(bytes.size()) + " bytes");
    }
    if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
        corrupt(source, "bad magic (not a demlab checkpoint)");
    }
    In header(bytes.data() + sizeof kMagic, kHeaderSize - sizeof kMagic, source);
    const auto frame_version = header.get(4, "frame_version");
    const auto body_size = header.get(8, "body_length");
    if (body_size != bytes.size() - kHeaderSize - kTrailerSize) {
        corrupt(source, "length field says " + std::to_string(body_size) +
                            " body bytes, file has " +
                            std::to_string(bytes.size() - kHeaderSize - kTrailerSize));
    }
    In trailer(bytes.data() + bytes.size() - kTrailerSize, kTrailerSize, source);
    const auto stored_crc = static_cast<std::uint32_t>(trailer.get(4, "crc32"));
    if (stored_crc != crc32(bytes.data(), bytes.size() - kTrailerSize)) {
        corrupt(source, "CRC-32 mismatch");
    }
    if (frame_version != kCheckpointFrameVersion) {
        throw Error(codes::checkpoint_corrupt,
                    "checkpoint " + source + " has frame version " + std::to_string(frame_version) +
                        ", this demlab reads " + std::to_string(kCheckpointFrameVersion));
    }

    In in(bytes.data() + kHeaderSize, body_size, source);
    CheckpointFile ck;
    ck.version = static_cast<std::uint32_t>(in.get(4, "version"));
    ck.spec_hash = in.string(in.get(4, "spec_hash length"), "spec_hash");
    const auto tables = in.get(4, "row_counts size");
    for (std::uint64_t i = 0; i < tables; ++i) {
        std::string name = in.string(in.get(4, "table name length"), "table name");
        const auto rows = static_cast<std::int64_t>(in.get(8, "table rows"));
        if (rows < 0) corrupt(source, "negative row count for " + name);
        ck.row_counts.emplace(std::move(name), rows);
    }
    ck.state = in.blob(in.get(8, "state length"), "state");
    if (!in.at_end()) corrupt(source, "trailing bytes after the state");
    return ck;
}

void save_checkpoint(const std::filesystem::path& path, const CheckpointFile& checkpoint) {
    write_file_atomically(path, encode_checkpoint(checkpoint));
}

std::optional<CheckpointFile> load_checkpoint(const std::filesystem::path& path) {
    std::error_code ec;
    if (!std::filesystem::exists(path, ec)) {
        if (ec)
            throw Error(codes::io, "cannot stat checkpoint " + path.string() + ": " + ec.message());
        return std::nullopt;
    }
    return decode_checkpoint(read_file(path), path.string());
}

}  // namespace demlab::store
