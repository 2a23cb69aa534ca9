// Self-service token rotation: a user replaces their own bearer token without an admin.
#include "api/problem.hpp"
#include "api/router.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

Response handle_rotate_token(Services& svc, const Caller& who) {
    if (who.token_sha256.empty()) {
        return problem(409, spec::codes::conflict, "No token to rotate",
                       "quickstart mode (no users configured) has no tokens; add users with "
                       "'demlabd user add NAME'");
    }
    const std::string token = random_hex(32);  // 256 bits from getrandom(2), as user add
    if (!svc.catalog.rotate_token(who.name, who.token_sha256, sha256_hex(token))) {
        return problem(409, spec::codes::conflict, "Token already replaced",
                       "this token was rotated or revoked meanwhile; use the newer token");
    }
    std::optional<std::int64_t> expires;
    for (const auto& u : svc.catalog.list_users())
        if (u.name == who.name) expires = u.expires_at;
    Response r = json_reply(200, {{"user", who.name},
                                  {"token", token},
                                  {"expires_at", expires ? nlohmann::json(rfc3339(*expires))
                                                         : nlohmann::json(nullptr)}});
    r.set("Cache-Control", "no-store");  // a secret: never kept by a proxy or a browser
    return r;
}

}  // namespace demlab::server::api
