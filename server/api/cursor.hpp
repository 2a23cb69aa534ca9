#pragma once
// Opaque, tamper-evident page cursors: base64url(JSON position) + "." + MAC, where the MAC is
// SHA-256(secret || "." || payload) truncated to 128 bits. The position binds the filter hash
// and sort order, so a cursor cannot be replayed against a different query.

#include <cstdint>
#include <optional>
#include <string>

namespace demlab::server::api {

struct CursorPosition {
    std::int64_t created_at = 0;
    std::string id;
    bool ascending = false;
    std::string filter_hash;
};

std::string encode_cursor(const CursorPosition& p, const std::string& secret);

/// nullopt if the cursor is malformed or its MAC does not match.
std::optional<CursorPosition> decode_cursor(const std::string& cursor, const std::string& secret);

}  // namespace demlab::server::api
