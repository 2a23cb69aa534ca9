#include "interop/text_number.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>

namespace demlab::interop {

std::string number_text(double v) {
    char buf[64];
    const auto res = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, res.ptr);
}

std::string integer_text(double v) {
    // Integers stored as float64 by the reader are exact up to 2^53.
    if (std::isfinite(v) && v == std::floor(v) && std::abs(v) < 9.0e15)
        return std::to_string(static_cast<std::int64_t>(v));
    return number_text(v);
}

}  // namespace demlab::interop
