#include "api/cursor.hpp"

#include <nlohmann/json.hpp>

#include "common/hmac.hpp"
#include "common/util.hpp"

namespace demlab::server::api {

namespace {
// 128 bits of HMAC-SHA256 over the cursor's payload.
std::string mac(const std::string& secret, const std::string& payload) {
    return hmac_sha256_hex(secret, payload).substr(0, 32);
}
}  // namespace

std::string encode_cursor(const CursorPosition& p, const std::string& secret) {
    nlohmann::json j = {{"c", p.created_at}, {"i", p.id}, {"a", p.ascending}, {"f", p.filter_hash}};
    std::string payload = base64url_encode(j.dump());
    return payload + "." + mac(secret, payload);
}

std::optional<CursorPosition> decode_cursor(const std::string& cursor, const std::string& secret) {
    auto dot = cursor.find('.');
    if (dot == std::string::npos) return std::nullopt;
    std::string payload = cursor.substr(0, dot);
    std::string tag = cursor.substr(dot + 1);
    // Constant-time comparison: the MAC must not leak through timing.
    if (!constant_time_equal(tag, mac(secret, payload))) return std::nullopt;
    auto raw = base64url_decode(payload);
    if (!raw) return std::nullopt;
    auto j = nlohmann::json::parse(*raw, nullptr, false);
    if (!j.is_object() || !j.contains("c") || !j["c"].is_number_integer() || !j.contains("i") ||
        !j["i"].is_string() || !j.contains("a") || !j["a"].is_boolean() || !j.contains("f") ||
        !j["f"].is_string()) {
        return std::nullopt;
    }
    return CursorPosition{j["c"].get<std::int64_t>(), j["i"].get<std::string>(), j["a"].get<bool>(),
                          j["f"].get<std::string>()};
}

}  // namespace demlab::server::api
