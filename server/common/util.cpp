#include "common/util.hpp"

#include <sys/random.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace demlab::server {

std::int64_t now_ms() {
    using namespace std::chrono;
    return duration_cast<milliseconds>(system_clock::now().time_since_epoch()).count();
}

std::string rfc3339(std::int64_t ms) {
    std::time_t secs = static_cast<std::time_t>(ms / 1000);
    std::tm tm{};
    gmtime_r(&secs, &tm);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900,
                  tm.tm_mon + 1, tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec,
                  static_cast<int>(ms % 1000));
    return buf;
}

std::optional<std::int64_t> parse_rfc3339(std::string_view s) {
    int y = 0, mo = 0, d = 0, h = 0, mi = 0, sec = 0;
    std::string str(s);
    std::size_t pos = 0;
    auto num = [&](int digits, int& out) {
        if (pos + digits > str.size()) return false;
        out = 0;
        for (int i = 0; i < digits; ++i) {
            char c = str[pos + i];
            if (c < '0' || c > '9') return false;
            out = out * 10 + (c - '0');
        }
        pos += digits;
        return true;
    };
    auto lit = [&](char c) {
        if (pos < str.size() && str[pos] == c) {
            ++pos;
            return true;
        }
        return false;
    };
    if (!num(4, y) || !lit('-') || !num(2, mo) || !lit('-') || !num(2, d)) return std::nullopt;
    int frac_ms = 0;
    int offset_min = 0;
    if (pos < str.size()) {
        if (!(lit('T') || lit('t') || lit(' '))) return std::nullopt;
        if (!num(2, h) || !lit(':') || !num(2, mi) || !lit(':') || !num(2, sec))
            return std::nullopt;
        if (lit('.')) {
            int digits = 0;
            while (pos < str.size() && str[pos] >= '0' && str[pos] <= '9') {
                if (digits < 3) frac_ms = frac_ms * 10 + (str[pos] - '0');
                ++digits;
                ++pos;
            }
            if (digits == 0) return std::nullopt;
            for (int i = digits; i < 3; ++i) frac_ms *= 10;
        }
        if (lit('Z') || lit('z')) {
        } else if (pos < str.size() && (str[pos] == '+' || str[pos] == '-')) {
            int sign = str[pos] == '-' ? -1 : 1;
            ++pos;
            int oh = 0, om = 0;
            if (!num(2, oh) || !lit(':') || !num(2, om)) return std::nullopt;
            offset_min = sign * (oh * 60 + om);
        } else {
            return std::nullopt;
        }
        if (pos != str.size()) return std::nullopt;
    }
    if (mo < 1 || mo > 12 || d < 1 || d > 31 || h > 23 || mi > 59 || sec > 60) return std::nullopt;
    std::tm tm{};
    tm.tm_year = y - 1900;
    tm.tm_mon = mo - 1;
    tm.tm_mday = d;
    tm.tm_hour = h;
    tm.tm_min = mi;
    tm.tm_sec = sec;
    std::time_t t = timegm(&tm);
    return (static_cast<std::int64_t>(t) - offset_min * 60) * 1000 + frac_ms;
}

std::string random_hex(std::size_t n) {
    // getrandom(2) draws from the same pool as /dev/urandom without opening a file per id.
    std::string raw(n, '\0');
    std::size_t got = 0;
    while (got < n) {
        ssize_t r = ::getrandom(raw.data() + got, n - got, 0);
        if (r < 0 && errno == EINTR) continue;
        if (r <= 0) throw std::runtime_error(std::string("getrandom: ") + std::strerror(errno));
        got += static_cast<std::size_t>(r);
    }
    static const char* hex = "0123456789abcdef";
    std::string out;
    out.reserve(2 * n);
    for (unsigned char c : raw) {
        out.push_back(hex[c >> 4]);
        out.push_back(hex[c & 0xf]);
    }
    return out;
}

std::string new_id(std::string_view prefix) {
    // ms time, then a per-process counter (ids created in the same millisecond keep their
    // creation order), then randomness (ids from different processes do not collide).
    static std::atomic<unsigned> counter{0};
    char buf[32];
    std::snprintf(buf, sizeof buf, "%012llx%04x", static_cast<unsigned long long>(now_ms()),
                  counter.fetch_add(1) & 0xffffu);
    return std::string(prefix) + buf + random_hex(2);
}

namespace {
constexpr std::string_view k_b64 =
    "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789-_";
}

std::string base64url_encode(std::string_view in) {
    std::string out;
    std::size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        std::uint32_t v = (std::uint32_t(static_cast<unsigned char>(in[i])) << 16) |
                          (std::uint32_t(static_cast<unsigned char>(in[i + 1])) << 8) |
                          std::uint32_t(static_cast<unsigned char>(in[i + 2]));
        out += k_b64[(v >> 18) & 63];
        out += k_b64[(v >> 12) & 63];
        out += k_b64[(v >> 6) & 63];
        out += k_b64[v & 63];
    }
    std::size_t rest = in.size() - i;
    if (rest > 0) {
        std::uint32_t v = std::uint32_t(static_cast<unsigned char>(in[i])) << 16;
        if (rest == 2) v |= std::uint32_t(static_cast<unsigned char>(in[i + 1])) << 8;
        out += k_b64[(v >> 18) & 63];
        out += k_b64[(v >> 12) & 63];
        if (rest == 2) out += k_b64[(v >> 6) & 63];
    }
    return out;
}

std::optional<std::string> base64url_decode(std::string_view in) {
    std::string out;
    std::uint32_t acc = 0;
    int bits = 0;
    for (char c : in) {
        auto p = k_b64.find(c);
        if (p == std::string_view::npos) return std::nullopt;
        acc = (acc << 6) | static_cast<std::uint32_t>(p);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<char>((acc >> bits) & 0xff));
        }
    }
    if (in.size() % 4 == 1) return std::nullopt;
    return out;
}

bool iequals(std::string_view a, std::string_view b) {
    if (a.size() != b.size()) return false;
    for (std::size_t i = 0; i < a.size(); ++i) {
        char x = a[i], y = b[i];
        if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
        if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
        if (x != y) return false;
    }
    return true;
}

}  // namespace demlab::server
