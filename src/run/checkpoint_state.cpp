#include "run/checkpoint_state.hpp"

#include <cstdint>
#include <cstring>
#include <stdexcept>

namespace demlab::run {

std::vector<std::byte> pack_state(const std::vector<std::byte>& dem,
                                  const std::vector<std::vector<double>>& parts) {
    std::size_t total = 8 + dem.size() + 8;
    for (const auto& v : parts) total += 8 + v.size() * sizeof(double);
    std::vector<std::byte> out(total);  // sized first: no growth, and each piece copied once
    std::size_t pos = 0;
    auto put = [&](const void* data, std::size_t bytes) {
        if (bytes > 0) std::memcpy(out.data() + pos, data, bytes);
        pos += bytes;
    };
    auto put_u64 = [&](std::uint64_t v) { put(&v, 8); };
    put_u64(dem.size());
    put(dem.data(), dem.size());
    put_u64(parts.size());
    for (const auto& v : parts) {
        put_u64(v.size());
        put(v.data(), v.size() * sizeof(double));
    }
    return out;
}

UnpackedState unpack_state(const std::vector<std::byte>& in) {
    std::size_t pos = 0;
    auto get_u64 = [&] {
        if (in.size() - pos < 8) throw std::runtime_error("checkpoint state truncated");
        std::uint64_t v;
        std::memcpy(&v, in.data() + pos, 8);
        pos += 8;
        return v;
    };
    UnpackedState u;
    const auto n = get_u64();
    if (in.size() - pos < n) throw std::runtime_error("checkpoint state truncated");
    u.dem.assign(in.begin() + static_cast<std::ptrdiff_t>(pos),
                 in.begin() + static_cast<std::ptrdiff_t>(pos + n));
    pos += n;
    const auto parts = get_u64();
    for (std::uint64_t k = 0; k < parts; ++k) {
        const auto len = get_u64();
        if ((in.size() - pos) / sizeof(double) < len)
            throw std::runtime_error("checkpoint state truncated");
        std::vector<double> v(len);
        if (len > 0)
            std::memcpy(v.data(), in.data() + pos, len * sizeof(double));  // empty: no pointer
        pos += len * sizeof(double);
        u.parts.push_back(std::move(v));
    }
    return u;
}

}  // namespace demlab::run
