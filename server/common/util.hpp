#pragma once
// Small helpers shared by the daemon: clocks, RFC 3339 times, random ids and tokens, base64url.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace demlab::server {

/// Milliseconds since the Unix epoch (system clock).
std::int64_t now_ms();

/// RFC 3339 UTC with millisecond precision, e.g. "2026-12-12T05:20:10.123Z".
std::string rfc3339(std::int64_t ms);

/// Parses RFC 3339 ("YYYY-MM-DDTHH:MM:SS[.fff](Z|+hh:mm)") or a plain date "YYYY-MM-DD".
std::optional<std::int64_t> parse_rfc3339(std::string_view s);

/// `n` random bytes from /dev/urandom, hex-encoded (2n characters). Throws if unavailable.
std::string random_hex(std::size_t n);

/// A new time-sortable job/campaign id: prefix + 12 hex digits of ms time + 4 of a process counter
/// + 4 random.
std::string new_id(std::string_view prefix);

std::string base64url_encode(std::string_view in);
std::optional<std::string> base64url_decode(std::string_view in);

/// Case-insensitive ASCII comparison.
bool iequals(std::string_view a, std::string_view b);

}  // namespace demlab::server
