// Users and their tokens, and what each user keeps stored.
#include "catalog/catalog.hpp"
#include "catalog/catalog_rows.hpp"
#include "common/util.hpp"

namespace demlab::server::catalog {

void Catalog::add_user(const std::string& name, const std::string& token_sha256,
                       const std::string& role, std::optional<std::int64_t> token_lifetime_ms) {
    writer_.run([&](Db& db) {
        const std::int64_t now = now_ms();
        std::optional<std::int64_t> expires;
        if (token_lifetime_ms) expires = now + *token_lifetime_ms;
        db.prepare(
              "INSERT INTO users(name, token_sha256, role, created_at, expires_at, "
              "token_lifetime_ms) VALUES (?,?,?,?,?,?) ON CONFLICT(name) DO UPDATE SET "
              "token_sha256=excluded.token_sha256, role=excluded.role, revoked_at=NULL, "
              "expires_at=excluded.expires_at, token_lifetime_ms=excluded.token_lifetime_ms")
            .bind(1, name)
            .bind(2, token_sha256)
            .bind(3, role)
            .bind(4, now)
            .bind(5, expires)
            .bind(6, token_lifetime_ms)
            .run();
    });
}

bool Catalog::rotate_token(const std::string& name, const std::string& old_sha256,
                           const std::string& new_sha256) {
    return writer_.run([&](Db& db) {
        db.prepare(
              "UPDATE users SET token_sha256=?, expires_at=CASE WHEN token_lifetime_ms IS NULL "
              "THEN NULL ELSE ? + token_lifetime_ms END WHERE name=? AND token_sha256=? AND "
              "revoked_at IS NULL")
            .bind(1, new_sha256)
            .bind(2, now_ms())
            .bind(3, name)
            .bind(4, old_sha256)
            .run();
        return db.changes() > 0;
    });
}

bool Catalog::revoke_user(const std::string& name) {
    return writer_.run([&](Db& db) {
        db.prepare("UPDATE users SET revoked_at=? WHERE name=? AND revoked_at IS NULL")
            .bind(1, now_ms())
            .bind(2, name)
            .run();
        return db.changes() > 0;
    });
}

std::vector<UserRow> Catalog::list_users() {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT name, role, created_at, revoked_at, expires_at, token_lifetime_ms FROM users "
        "ORDER BY name");
    std::vector<UserRow> out;
    while (s.step())
        out.push_back({s.text(0), s.text(1), s.i64(2), s.opt_i64(3), s.opt_i64(4), s.opt_i64(5)});
    return out;
}

std::optional<UserRow> Catalog::user_by_token_hash(const std::string& token_sha256) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT name, role, created_at, revoked_at, expires_at, token_lifetime_ms FROM users "
        "WHERE token_sha256=? AND revoked_at IS NULL");
    s.bind(1, token_sha256);
    if (!s.step()) return std::nullopt;
    return UserRow{s.text(0), s.text(1), s.i64(2), s.opt_i64(3), s.opt_i64(4), s.opt_i64(5)};
}

std::int64_t Catalog::stored_bytes(const std::string& owner) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT coalesce(sum(r.payload_size), 0) FROM results r JOIN jobs j ON j.id = r.job_id "
        "WHERE j.owner=? AND j.purged_at IS NULL");
    s.bind(1, owner);
    return s.step() ? s.i64(0) : 0;
}

std::int64_t Catalog::active_user_count() {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT count(*) FROM users WHERE revoked_at IS NULL");
    s.step();
    return s.i64(0);
}

}  // namespace demlab::server::catalog
