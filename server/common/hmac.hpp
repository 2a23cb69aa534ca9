#pragma once
// HMAC-SHA256 from OpenSSL's libcrypto: the MAC of pagination cursors (a keyed hash of
// secret + "." + payload, as before, is open to length extension).

#include <string>
#include <string_view>

namespace demlab::server {

/// Lower-case hex HMAC-SHA256 of `data` under `key`.
std::string hmac_sha256_hex(std::string_view key, std::string_view data);

/// Equality of two strings in time that depends only on their lengths (MAC checks).
bool constant_time_equal(std::string_view a, std::string_view b);

}  // namespace demlab::server
