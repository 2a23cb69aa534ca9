// Submitting, reading, listing and cancelling jobs; the catalog's counts and its cursor secret.
#include "catalog/catalog.hpp"

#include <algorithm>

#include "catalog/catalog_rows.hpp"
#include "common/util.hpp"

namespace demlab::server::catalog {

bool is_state(const std::string& s) {
    return std::find_if(std::begin(k_states), std::end(k_states),
                        [&](const char* x) { return s == x; }) != std::end(k_states);
}

bool is_terminal(const std::string& state) {
    return state == "succeeded" || state == "failed" || state == "cancelled";
}

Catalog::Catalog(const std::filesystem::path& db_file, WriterOptions options)
    : writer_(db_file, options), readers_(db_file, options.busy_timeout_ms) {}

SubmitOutcome Catalog::submit(const SubmitRequest& req) {
    return writer_.run([&](Db& db) {
        SubmitOutcome out;
        if (req.idempotency_key) {
            auto s = db.prepare(
                "SELECT body_sha256, status, response, location FROM idempotency WHERE owner=? "
                "AND key=?");
            s.bind(1, req.owner).bind(2, *req.idempotency_key);
            if (s.step()) {
                if (s.text(0) != req.body_sha256) {
                    out.kind = SubmitOutcome::Kind::idempotency_conflict;
                    return out;
                }
                out.kind = SubmitOutcome::Kind::replayed;
                out.response = {static_cast<int>(s.i64(1)), s.text(2), s.text(3)};
                return out;
            }
        }
        auto remember = [&](const StoredResponse& r) {
            if (!req.idempotency_key) return;
            db.prepare(
                  "INSERT INTO idempotency(owner, key, body_sha256, status, response, "
                  "location, created_at) VALUES (?,?,?,?,?,?,?)")
                .bind(1, req.owner)
                .bind(2, *req.idempotency_key)
                .bind(3, req.body_sha256)
                .bind(4, r.status)
                .bind(5, r.body)
                .bind(6, r.location)
                .bind(7, now_ms())
                .run();
        };
        // A single experiment identical to one that already succeeded: hand that one back.
        if (!req.force && !req.campaign_name && req.jobs.size() == 1) {
            auto s = db.prepare(req.dedupe_any_owner
                                    ? "SELECT id FROM jobs WHERE spec_hash=? AND "
                                      "state='succeeded' AND purged_at IS NULL ORDER BY "
                                      "created_at LIMIT 1"
                                    : "SELECT id FROM jobs WHERE spec_hash=? AND "
                                      "state='succeeded' AND purged_at IS NULL AND owner=? "
                                      "ORDER BY created_at LIMIT 1");
            s.bind(1, req.jobs[0].spec_hash);
            if (!req.dedupe_any_owner) s.bind(2, req.owner);
            if (s.step()) {
                std::string existing = s.text(0);
                out.kind = SubmitOutcome::Kind::existing;
                out.job_ids = {existing};
                out.response = req.make_response(out.job_ids, std::nullopt, existing);
                remember(out.response);
                return out;
            }
        }
        if (req.max_queued_per_user > 0) {
            auto s = db.prepare("SELECT n FROM queued_counts WHERE owner=?");
            s.bind(1, req.owner);
            out.queued_now = s.step() ? s.i64(0) : 0;
            if (out.queued_now + static_cast<std::int64_t>(req.jobs.size()) >
                req.max_queued_per_user) {
                out.kind = SubmitOutcome::Kind::queue_full;
                return out;
            }
        }
        std::int64_t now = now_ms();
        std::optional<std::string> campaign_id;
        if (req.campaign_name) {
            campaign_id = new_id("c");
            db.prepare(
                  "INSERT INTO campaigns(id, owner, name, body, job_count, created_at) "
                  "VALUES (?,?,?,?,?,?)")
                .bind(1, *campaign_id)
                .bind(2, req.owner)
                .bind(3, *req.campaign_name)
                .bind(4, req.campaign_body.dump())
                .bind(5, static_cast<std::int64_t>(req.jobs.size()))
                .bind(6, now)
                .run();
        }
        auto ins = db.prepare(
            "INSERT INTO jobs(id, owner, state, priority, spec, spec_hash, campaign_id, series, n, "
            "phi, gamma_o, condition, seed, created_at, updated_at, label) "
            "VALUES (?,?,'queued',?,?,?,?,?,?,?,?,?,?,?,?,?)");
        for (const auto& j : req.jobs) {
            std::string id = new_id("j");
            ins.reset();
            ins.bind(1, id)
                .bind(2, req.owner)
                .bind(3, j.priority)
                .bind(4, j.canonical_spec.dump())
                .bind(5, j.spec_hash)
                .bind(6, campaign_id)
                .bind(7, j.index.series)
                .bind(8, j.index.n)
                .bind(9, j.index.phi)
                .bind(10, j.index.gamma_o)
                .bind(11, j.index.condition)
                .bind(12, j.index.seed)
                .bind(13, now)
                .bind(14, now)
                .bind(15, j.index.label);
            ins.run();
            state_event(db, id, "queued");
            out.job_ids.push_back(id);
        }
        out.kind = SubmitOutcome::Kind::created;
        out.response = req.make_response(out.job_ids, campaign_id, std::nullopt);
        remember(out.response);
        return out;
    });
}

std::optional<JobRow> Catalog::get_job(const std::string& id) {
    auto db = readers_.acquire();
    auto s = db->prepare(std::string("SELECT ") + k_job_cols + " FROM jobs WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return read_job(s);
}

std::vector<JobRow> Catalog::list_jobs(const JobFilter& f) {
    std::string sql = std::string("SELECT ") + k_job_cols + " FROM jobs WHERE 1=1";
    std::vector<std::function<void(Stmt&, int)>> binds;
    auto add = [&](const std::string& clause, auto value) {
        sql += " AND " + clause;
        binds.push_back([value](Stmt& s, int i) { s.bind(i, value); });
    };
    if (!f.states.empty()) {
        sql += " AND state IN (";
        for (std::size_t i = 0; i < f.states.size(); ++i) {
            sql += i ? ",?" : "?";
            std::string v = f.states[i];
            binds.push_back([v](Stmt& s, int k) { s.bind(k, v); });
        }
        sql += ")";
    }
    if (f.owner) add("owner=?", *f.owner);
    if (f.series) add("series=?", *f.series);
    if (f.condition) add("condition=?", *f.condition);
    if (f.campaign) add("campaign_id=?", *f.campaign);
    if (f.label) add("label=?", *f.label);
    if (f.n) add("n=?", *f.n);
    // Reals compare with a small tolerance: 0.1 typed by a user must match 0.1 stored.
    if (f.phi) add("abs(phi-?) <= 1e-9", *f.phi);
    if (f.gamma_o) add("abs(gamma_o-?) <= 1e-12", *f.gamma_o);
    if (f.created_after) add("created_at>?", *f.created_after);
    if (f.created_before) add("created_at<?", *f.created_before);
    if (f.after) {
        std::int64_t c = f.after->first;
        std::string id = f.after->second;
        sql += f.ascending ? " AND (created_at>? OR (created_at=? AND id>?))"
                           : " AND (created_at<? OR (created_at=? AND id<?))";
        binds.push_back([c](Stmt& s, int i) { s.bind(i, c); });
        binds.push_back([c](Stmt& s, int i) { s.bind(i, c); });
        binds.push_back([id](Stmt& s, int i) { s.bind(i, id); });
    }
    sql += f.ascending ? " ORDER BY created_at ASC, id ASC" : " ORDER BY created_at DESC, id DESC";
    sql += " LIMIT " + std::to_string(std::clamp(f.limit, 1, 1001));
    auto db = readers_.acquire();
    auto s = db->prepare(sql);
    for (std::size_t i = 0; i < binds.size(); ++i) binds[i](s, static_cast<int>(i + 1));
    std::vector<JobRow> out;
    while (s.step()) out.push_back(read_job(s));
    return out;
}

CancelOutcome Catalog::request_cancel(const std::string& id, const std::string& requester,
                                      bool admin) {
    return writer_.run([&](Db& db) {
        auto s = db.prepare("SELECT owner, state, attempts FROM jobs WHERE id=?");
        s.bind(1, id);
        if (!s.step()) return CancelOutcome::not_found;
        std::string owner = s.text(0), state = s.text(1);
        int attempt = static_cast<int>(s.i64(2));
        if (!admin && owner != requester) return CancelOutcome::forbidden;
        std::int64_t now = now_ms();
        if (state == "queued") {
            db.prepare(
                  "UPDATE jobs SET state='cancelled', cancel_requested=1, finished_at=?, "
                  "updated_at=?, revision=revision+1 WHERE id=?")
                .bind(1, now)
                .bind(2, now)
                .bind(3, id)
                .run();
            state_event(db, id, "cancelled");
            return CancelOutcome::cancelled;
        }
        if (state == "running") {
            db.prepare(
                  "UPDATE jobs SET state='cancelling', cancel_requested=1, updated_at=?, "
                  "revision=revision+1 WHERE id=?")
                .bind(1, now)
                .bind(2, id)
                .run();
            state_event(db, id, "cancelling", {{"attempt", attempt}});
            return CancelOutcome::cancelling;
        }
        if (state == "cancelling" || state == "cancelled") return CancelOutcome::already;
        return CancelOutcome::conflict;
    });
}

std::vector<std::pair<std::string, std::int64_t>> Catalog::state_counts() {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT state, count(*) FROM jobs GROUP BY state");
    std::vector<std::pair<std::string, std::int64_t>> out;
    while (s.step()) out.emplace_back(s.text(0), s.i64(1));
    return out;
}

std::string Catalog::cursor_secret() {
    std::lock_guard lk(rr_mu_);
    if (!secret_.empty()) return secret_;
    secret_ = writer_.run([](Db& db) {
        auto s = db.prepare("SELECT value FROM meta WHERE key='cursor_secret'");
        if (s.step()) return s.text(0);
        std::string v = random_hex(32);
        db.prepare("INSERT INTO meta(key, value) VALUES ('cursor_secret', ?)").bind(1, v).run();
        return v;
    });
    return secret_;
}

}  // namespace demlab::server::catalog
