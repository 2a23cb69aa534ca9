#include "catalog/catalog.hpp"

#include <algorithm>
#include <cmath>

#include "common/log.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::catalog {

bool is_state(const std::string& s) {
    return std::find_if(std::begin(k_states), std::end(k_states),
                        [&](const char* x) { return s == x; }) != std::end(k_states);
}

bool is_terminal(const std::string& state) {
    return state == "succeeded" || state == "failed" || state == "cancelled";
}

namespace {

constexpr const char* k_job_cols =
    "id, owner, state, priority, spec, spec_hash, campaign_id, series, n, phi, gamma_o, "
    "condition, seed, created_at, updated_at, started_at, finished_at, progress, strain, eta_s, "
    "particle_steps_per_s, step, planned_steps, stage, attempts, cancel_requested, error_code, "
    "error_kind, error_message, integrity_flag, revision, pinned_by, pinned_at, purged_at, label";

JobRow read_job(const Stmt& s) {
    JobRow j;
    j.id = s.text(0);
    j.owner = s.text(1);
    j.state = s.text(2);
    j.priority = static_cast<int>(s.i64(3));
    j.spec = s.text(4);
    j.spec_hash = s.text(5);
    j.campaign_id = s.opt_text(6);
    j.index.series = s.opt_text(7);
    j.index.n = s.opt_i64(8);
    j.index.phi = s.opt_f64(9);
    j.index.gamma_o = s.opt_f64(10);
    j.index.condition = s.opt_text(11);
    j.index.seed = s.opt_i64(12);
    j.created_at = s.i64(13);
    j.updated_at = s.i64(14);
    j.started_at = s.opt_i64(15);
    j.finished_at = s.opt_i64(16);
    j.progress = s.f64(17);
    j.strain = s.opt_f64(18);
    j.eta_s = s.opt_f64(19);
    j.particle_steps_per_s = s.opt_f64(20);
    j.step = s.opt_i64(21);
    j.planned_steps = s.opt_i64(22);
    j.stage = s.opt_text(23);
    j.attempts = static_cast<int>(s.i64(24));
    j.cancel_requested = s.i64(25) != 0;
    j.error_code = s.opt_text(26);
    j.error_kind = s.opt_text(27);
    j.error_message = s.opt_text(28);
    j.integrity_flag = s.i64(29) != 0;
    j.revision = s.i64(30);
    j.pinned_by = s.opt_text(31);
    j.pinned_at = s.opt_i64(32);
    j.purged_at = s.opt_i64(33);
    j.index.label = s.opt_text(34);
    return j;
}

void add_event(Db& db, const std::string& job_id, const std::string& type,
               const nlohmann::json& data) {
    db.prepare("INSERT INTO events(job_id, type, data, created_at) VALUES (?,?,?,?)")
        .bind(1, job_id)
        .bind(2, type)
        .bind(3, data.dump())
        .bind(4, now_ms())
        .run();
}

void state_event(Db& db, const std::string& job_id, const std::string& state,
                 const nlohmann::json& extra = nlohmann::json::object()) {
    nlohmann::json d = extra;
    d["state"] = state;
    d["job_id"] = job_id;
    add_event(db, job_id, "state", d);
}

std::optional<std::string> job_state(Db& db, const std::string& id) {
    auto s = db.prepare("SELECT state FROM jobs WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    return s.text(0);
}

void close_attempt(Db& db, const std::string& id, int attempt, const std::string& outcome,
                   const std::optional<std::string>& code) {
    db.prepare(
          "UPDATE attempts SET ended_at=?, outcome=?, error_code=? WHERE job_id=? AND n=? "
          "AND ended_at IS NULL")
        .bind(1, now_ms())
        .bind(2, outcome)
        .bind(3, code)
        .bind(4, id)
        .bind(5, attempt)
        .run();
}

// Attempts that the job itself used up: system errors and worker faults, not stops.
int charged_attempts(Db& db, const std::string& id) {
    auto s =
        db.prepare(std::string("SELECT count(*) FROM attempts WHERE job_id=? AND outcome IN ") +
                   k_charged_outcomes);
    s.bind(1, id);
    return s.step() ? static_cast<int>(s.i64(0)) : 0;
}

// True if `attempt` is the job's current attempt and it is still active (the fence).
bool fenced_ok(Db& db, const std::string& id, int attempt) {
    auto s = db.prepare("SELECT attempts, state FROM jobs WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return false;
    std::string st = s.text(1);
    return s.i64(0) == attempt && (st == "running" || st == "cancelling");
}

}  // namespace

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

std::optional<Claim> Catalog::claim_next(const std::string& boot_id, std::int64_t lease_ms,
                                         const std::set<std::string>& skip_owners) {
    return writer_.run([&](Db& db) -> std::optional<Claim> {
        std::vector<std::string> owners;
        {
            auto s = db.prepare("SELECT owner FROM queued_counts WHERE n > 0 ORDER BY owner");
            while (s.step()) {
                if (!skip_owners.count(s.text(0))) owners.push_back(s.text(0));
            }
        }
        if (owners.empty()) return std::nullopt;
        // Fair share: the first owner after the one served last, wrapping around.
        std::string owner = owners.front();
        for (const auto& o : owners) {
            if (o > last_owner_) {
                owner = o;
                break;
            }
        }
        auto s = db.prepare(std::string("SELECT ") + k_job_cols +
                            " FROM jobs WHERE state='queued' AND owner=? ORDER BY priority DESC, "
                            "created_at ASC, id ASC LIMIT 1");
        s.bind(1, owner);
        if (!s.step()) return std::nullopt;
        JobRow job = read_job(s);
        std::int64_t now = now_ms();
        int attempt = job.attempts + 1;
        db.prepare(
              "UPDATE jobs SET state='running', attempts=?, started_at=coalesce(started_at,?), "
              "updated_at=?, revision=revision+1 WHERE id=? AND state='queued'")
            .bind(1, attempt)
            .bind(2, now)
            .bind(3, now)
            .bind(4, job.id)
            .run();
        db.prepare(
              "INSERT INTO attempts(job_id, n, boot_id, lease_expires_at, started_at) "
              "VALUES (?,?,?,?,?)")
            .bind(1, job.id)
            .bind(2, attempt)
            .bind(3, boot_id)
            .bind(4, now + lease_ms)
            .bind(5, now)
            .run();
        state_event(db, job.id, "running", {{"attempt", attempt}});
        last_owner_ = owner;
        job.state = "running";
        job.attempts = attempt;
        return Claim{job, attempt};
    });
}

void Catalog::set_executor_ref(const std::string& id, int attempt, const std::string& ref) {
    writer_.run([&](Db& db) {
        db.prepare("UPDATE attempts SET executor_ref=? WHERE job_id=? AND n=?")
            .bind(1, ref)
            .bind(2, id)
            .bind(3, attempt)
            .run();
    });
}

std::vector<ActiveAttempt> Catalog::active_attempts() {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT j.id, j.owner, j.state, j.attempts, a.executor_ref, j.cancel_requested, "
        "coalesce(a.boot_id, '') FROM jobs j LEFT JOIN attempts a ON a.job_id=j.id AND "
        "a.n=j.attempts WHERE j.state IN ('running','cancelling') ORDER BY j.created_at, j.id");
    std::vector<ActiveAttempt> out;
    while (s.step()) {
        ActiveAttempt a;
        a.job_id = s.text(0);
        a.owner = s.text(1);
        a.state = s.text(2);
        a.attempt = static_cast<int>(s.i64(3));
        a.executor_ref = s.opt_text(4);
        a.cancel_requested = s.i64(5) != 0;
        a.boot_id = s.text(6);
        out.push_back(std::move(a));
    }
    return out;
}

void Catalog::post_progress(const std::string& id, int attempt, const ProgressRow& p, bool event) {
    writer_.post([=](Db& db) {
        db.prepare(
              "UPDATE jobs SET progress=?, strain=?, eta_s=?, particle_steps_per_s=?, step=?, "
              "planned_steps=?, stage=?, updated_at=?, revision=revision+1 WHERE id=? AND "
              "attempts=? AND state IN ('running','cancelling')")
            .bind(1, std::clamp(p.fraction, 0.0, 1.0))
            .bind(2, p.strain)
            .bind(3, p.eta_s)
            .bind(4, p.particle_steps_per_s)
            .bind(5, p.step)
            .bind(6, p.planned_steps)
            .bind(7, p.stage)
            .bind(8, now_ms())
            .bind(9, id)
            .bind(10, attempt)
            .run();
        if (event && db.changes() > 0) {
            add_event(db, id, "progress",
                      {{"job_id", id},
                       {"progress", std::clamp(p.fraction, 0.0, 1.0)},
                       {"strain", p.strain},
                       {"eta_s", p.eta_s},
                       {"step", p.step},
                       {"planned_steps", p.planned_steps},
                       {"stage", p.stage}});
        }
    });
}

void Catalog::renew_lease(const std::string& id, int attempt, std::int64_t lease_ms) {
    writer_.post([=](Db& db) {
        db.prepare(
              "UPDATE attempts SET lease_expires_at=? WHERE job_id=? AND n=? AND ended_at "
              "IS NULL")
            .bind(1, now_ms() + lease_ms)
            .bind(2, id)
            .bind(3, attempt)
            .run();
    });
}

bool Catalog::finish_success(const std::string& id, int attempt, const ResultRow& r) {
    return writer_.run([&](Db& db) {
        if (!fenced_ok(db, id, attempt)) return false;
        std::int64_t now = now_ms();
        db.prepare(
              "INSERT OR REPLACE INTO results(job_id, summary, payload_path, payload_size, "
              "payload_sha256, steps, wall_time_s, code_version, created_at) VALUES "
              "(?,?,?,?,?,?,?,?,?)")
            .bind(1, id)
            .bind(2, r.summary.dump())
            .bind(3, r.payload_path)
            .bind(4, r.payload_size)
            .bind(5, r.payload_sha256)
            .bind(6, r.steps)
            .bind(7, r.wall_time_s)
            .bind(8, r.code_version)
            .bind(9, now)
            .run();
        // A cancel that raced with the last step loses: the work is done and durable. The
        // strain shown from now on is where the run ended, not its last throttled sample.
        std::optional<double> final_strain;
        if (r.summary.is_object() && r.summary.contains("gamma_final") &&
            r.summary["gamma_final"].is_number())
            final_strain = r.summary["gamma_final"].get<double>();
        db.prepare(
              "UPDATE jobs SET state='succeeded', progress=1, eta_s=0, strain=COALESCE(?, strain), "
              "finished_at=?, updated_at=?, revision=revision+1 WHERE id=?")
            .bind(1, final_strain)
            .bind(2, now)
            .bind(3, now)
            .bind(4, id)
            .run();
        close_attempt(db, id, attempt, "succeeded", std::nullopt);
        state_event(db, id, "succeeded");
        return true;
    });
}

bool Catalog::finish_failure(const std::string& id, int attempt, std::string_view error_code,
                             const std::string& kind, const std::string& message, bool retry,
                             int max_attempts) {
    const std::string code(error_code);
    return writer_.run([&](Db& db) {
        if (!fenced_ok(db, id, attempt)) return false;
        std::int64_t now = now_ms();
        close_attempt(db, id, attempt, "failed", code);
        auto st = job_state(db, id);
        bool cancel_pending = st && *st == "cancelling";
        if (retry && charged_attempts(db, id) < max_attempts && !cancel_pending) {
            db.prepare(
                  "UPDATE jobs SET state='queued', error_code=?, error_kind=?, "
                  "error_message=?, updated_at=?, revision=revision+1 WHERE id=?")
                .bind(1, code)
                .bind(2, kind)
                .bind(3, message)
                .bind(4, now)
                .bind(5, id)
                .run();
            state_event(db, id, "queued", {{"retry_after_error", code}});
            return true;
        }
        db.prepare(
              "UPDATE jobs SET state='failed', error_code=?, error_kind=?, error_message=?, "
              "finished_at=?, updated_at=?, revision=revision+1 WHERE id=?")
            .bind(1, code)
            .bind(2, kind)
            .bind(3, message)
            .bind(4, now)
            .bind(5, now)
            .bind(6, id)
            .run();
        state_event(db, id, "failed", {{"error", {{"code", code}, {"kind", kind}}}});
        return true;
    });
}

bool Catalog::finish_cancelled(const std::string& id, int attempt) {
    return writer_.run([&](Db& db) {
        if (!fenced_ok(db, id, attempt)) return false;
        std::int64_t now = now_ms();
        close_attempt(db, id, attempt, "cancelled", std::nullopt);
        db.prepare(
              "UPDATE jobs SET state='cancelled', finished_at=?, updated_at=?, "
              "revision=revision+1 WHERE id=?")
            .bind(1, now)
            .bind(2, now)
            .bind(3, id)
            .run();
        state_event(db, id, "cancelled");
        return true;
    });
}

bool Catalog::requeue_interrupted(const std::string& id, int attempt, const std::string& reason) {
    return writer_.run([&](Db& db) {
        if (!fenced_ok(db, id, attempt)) return false;
        std::int64_t now = now_ms();
        close_attempt(db, id, attempt, "interrupted", reason);
        auto st = job_state(db, id);
        if (st && *st == "cancelling") {
            db.prepare(
                  "UPDATE jobs SET state='cancelled', finished_at=?, updated_at=?, "
                  "revision=revision+1 WHERE id=?")
                .bind(1, now)
                .bind(2, now)
                .bind(3, id)
                .run();
            state_event(db, id, "cancelled");
        } else {
            db.prepare(
                  "UPDATE jobs SET state='queued', updated_at=?, revision=revision+1 WHERE "
                  "id=?")
                .bind(1, now)
                .bind(2, id)
                .run();
            state_event(db, id, "queued", {{"reason", reason}});
        }
        return true;
    });
}

std::vector<std::string> Catalog::cancelling_job_ids() {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT id FROM jobs WHERE state='cancelling'");
    std::vector<std::string> out;
    while (s.step()) out.push_back(s.text(0));
    return out;
}

std::vector<std::pair<std::string, std::string>> Catalog::specs_to_run() {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT id, spec FROM jobs WHERE state IN ('queued','running')");
    std::vector<std::pair<std::string, std::string>> out;
    while (s.step()) out.emplace_back(s.text(0), s.text(1));
    return out;
}

void Catalog::flag_integrity(const std::string& id) {
    writer_.run([&](Db& db) {
        db.prepare("UPDATE jobs SET integrity_flag=1, updated_at=?, revision=revision+1 WHERE id=?")
            .bind(1, now_ms())
            .bind(2, id)
            .run();
        add_event(db, id, "integrity", {{"job_id", id}, {"code", spec::codes::payload_integrity}});
    });
    log::error("payload.integrity",
               "payload missing or its SHA-256 differs from the catalog; "
               "job flagged",
               id, spec::codes::payload_integrity);
}

RecoveryReport Catalog::recover(const std::string& boot_id, int max_attempts) {
    return recover(boot_id, max_attempts, std::set<std::string>{});
}

RecoveryReport Catalog::recover(const std::string& boot_id, int max_attempts,
                                const std::set<std::string>& crashed) {
    return writer_.run([&](Db& db) {
        RecoveryReport rep;
        std::int64_t now = now_ms();
        struct Row {
            std::string id, state;
            int attempts;
        };
        std::vector<Row> rows;
        {
            auto s = db.prepare(
                "SELECT id, state, attempts FROM jobs WHERE state IN ('running','cancelling')");
            while (s.step()) rows.push_back({s.text(0), s.text(1), static_cast<int>(s.i64(2))});
        }
        for (const auto& r : rows) {
            // Only one daemon holds the data directory (lock file), so every active attempt
            // from another boot belongs to a dead process: its lease is void now.
            const bool faulted = crashed.contains(r.id);
            db.prepare(
                  "UPDATE attempts SET ended_at=?, outcome=?, error_code="
                  "'demlab.system.007' WHERE job_id=? AND ended_at IS NULL AND "
                  "boot_id<>?")
                .bind(1, now)
                .bind(2, faulted ? "crashed" : "lost")
                .bind(3, r.id)
                .bind(4, boot_id)
                .run();
            if (r.state == "cancelling") {
                db.prepare(
                      "UPDATE jobs SET state='cancelled', finished_at=?, updated_at=?, "
                      "revision=revision+1 WHERE id=?")
                    .bind(1, now)
                    .bind(2, now)
                    .bind(3, r.id)
                    .run();
                state_event(db, r.id, "cancelled", {{"reason", "cancel recorded before restart"}});
                ++rep.cancelled;
            } else if (faulted && charged_attempts(db, r.id) >= max_attempts) {
                db.prepare(
                      "UPDATE jobs SET state='failed', error_code='demlab.system.007',"
                      " error_kind='system', error_message='the worker running this job "
                      "faulted, or failed with a system error, on every attempt', finished_at=?, "
                      "updated_at=?, revision=revision+1 WHERE id=?")
                    .bind(1, now)
                    .bind(2, now)
                    .bind(3, r.id)
                    .run();
                state_event(db, r.id, "failed",
                            {{"error", {{"code", spec::codes::lost_in_restarts}}}});
                ++rep.failed;
            } else {
                db.prepare(
                      "UPDATE jobs SET state='queued', updated_at=?, revision=revision+1 "
                      "WHERE id=?")
                    .bind(1, now)
                    .bind(2, r.id)
                    .run();
                state_event(db, r.id, "queued", {{"reason", "daemon restart; resumes"}});
                ++rep.requeued;
            }
        }
        return rep;
    });
}

std::vector<EventRow> Catalog::events_after(const std::string& job_id, std::int64_t after_id,
                                            int limit) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT id, job_id, type, data, created_at FROM events WHERE job_id=? AND id>? ORDER BY "
        "id LIMIT ?");
    s.bind(1, job_id).bind(2, after_id).bind(3, limit);
    std::vector<EventRow> out;
    while (s.step()) out.push_back({s.i64(0), s.text(1), s.text(2), s.text(3), s.i64(4)});
    return out;
}

std::optional<ResultRow> Catalog::get_result(const std::string& job_id) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT job_id, summary, payload_path, payload_size, payload_sha256, steps, wall_time_s, "
        "code_version, created_at FROM results WHERE job_id=?");
    s.bind(1, job_id);
    if (!s.step()) return std::nullopt;
    ResultRow r;
    r.job_id = s.text(0);
    r.summary = nlohmann::json::parse(s.text(1), nullptr, false);
    r.payload_path = s.text(2);
    r.payload_size = s.i64(3);
    r.payload_sha256 = s.text(4);
    r.steps = s.i64(5);
    r.wall_time_s = s.f64(6);
    r.code_version = s.text(7);
    r.created_at = s.i64(8);
    return r;
}

std::optional<CampaignRow> Catalog::get_campaign(const std::string& id) {
    auto db = readers_.acquire();
    auto s = db->prepare(
        "SELECT id, owner, name, body, job_count, created_at FROM campaigns WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return std::nullopt;
    CampaignRow c;
    c.id = s.text(0);
    c.owner = s.text(1);
    c.name = s.opt_text(2);
    c.body = nlohmann::json::parse(s.text(3), nullptr, false);
    c.job_count = s.i64(4);
    c.created_at = s.i64(5);
    return c;
}

std::vector<std::pair<std::string, std::int64_t>> Catalog::campaign_state_counts(
    const std::string& id) {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT state, count(*) FROM jobs WHERE campaign_id=? GROUP BY state");
    s.bind(1, id);
    std::vector<std::pair<std::string, std::int64_t>> out;
    while (s.step()) out.emplace_back(s.text(0), s.i64(1));
    return out;
}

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

std::vector<std::pair<std::string, std::int64_t>> Catalog::state_counts() {
    auto db = readers_.acquire();
    auto s = db->prepare("SELECT state, count(*) FROM jobs GROUP BY state");
    std::vector<std::pair<std::string, std::int64_t>> out;
    while (s.step()) out.emplace_back(s.text(0), s.i64(1));
    return out;
}

PinOutcome Catalog::set_pin(const std::string& id, const std::string& requester, bool pin) {
    return writer_.run([&](Db& db) {
        auto s = db.prepare("SELECT owner, purged_at, pinned_at FROM jobs WHERE id=?");
        s.bind(1, id);
        if (!s.step()) return PinOutcome::not_found;
        if (s.text(0) != requester) return PinOutcome::forbidden;
        if (pin && !s.is_null(1)) return PinOutcome::purged;
        bool pinned = !s.is_null(2);
        if (pin == pinned) return PinOutcome::unchanged;
        std::int64_t now = now_ms();
        if (pin) {
            db.prepare(
                  "UPDATE jobs SET pinned_by=?, pinned_at=?, updated_at=?, revision=revision+1 "
                  "WHERE id=?")
                .bind(1, requester)
                .bind(2, now)
                .bind(3, now)
                .bind(4, id)
                .run();
        } else {
            db.prepare(
                  "UPDATE jobs SET pinned_by=NULL, pinned_at=NULL, updated_at=?, "
                  "revision=revision+1 WHERE id=?")
                .bind(1, now)
                .bind(2, id)
                .run();
        }
        add_event(db, id, pin ? "pinned" : "unpinned", {{"job_id", id}, {"by", requester}});
        return PinOutcome::changed;
    });
}

std::vector<PurgedJob> Catalog::mark_expired(const RetentionPolicy& p, std::int64_t now,
                                             int limit) {
    if (!p.active()) return {};
    return writer_.run([&](Db& db) {
        std::vector<PurgedJob> out;
        auto pick = [&](const char* states, std::int64_t age_ms) {
            auto s = db.prepare(std::string("SELECT j.id, j.state, r.payload_path FROM jobs j "
                                            "LEFT JOIN results r ON r.job_id=j.id WHERE "
                                            "j.state IN ") +
                                states +
                                " AND j.pinned_at IS NULL AND j.purged_at IS NULL AND "
                                "j.finished_at IS NOT NULL AND j.finished_at <= ? ORDER BY "
                                "j.finished_at LIMIT ?");
            s.bind(1, now - age_ms).bind(2, limit - static_cast<int>(out.size()));
            while (s.step()) out.push_back({s.text(0), s.text(1), s.opt_text(2)});
        };
        if (p.failed_ms) pick("('failed','cancelled')", *p.failed_ms);
        if (p.succeeded_ms && static_cast<int>(out.size()) < limit) {
            pick("('succeeded')", *p.succeeded_ms);
        }
        // Marked in the same transaction that chose them: a pin that commits later sees
        // purged_at and is refused, one that committed earlier kept the job out of the list.
        auto mark =
            db.prepare("UPDATE jobs SET purged_at=?, updated_at=?, revision=revision+1 WHERE id=?");
        for (const auto& j : out) {
            mark.reset();
            mark.bind(1, now).bind(2, now_ms()).bind(3, j.id).run();
            add_event(db, j.id, "purged", {{"job_id", j.id}, {"state", j.state}});
        }
        return out;
    });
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

nlohmann::json job_to_json(const JobRow& j) {
    using nlohmann::json;
    json o = {{"id", j.id},
              {"owner", j.owner},
              {"state", j.state},
              {"priority", j.priority},
              {"spec_hash", j.spec_hash},
              {"progress", j.progress},
              {"attempts", j.attempts},
              {"created_at", rfc3339(j.created_at)},
              {"updated_at", rfc3339(j.updated_at)},
              {"revision", j.revision}};
    o["campaign_id"] = j.campaign_id ? json(*j.campaign_id) : json(nullptr);
    o["started_at"] = j.started_at ? json(rfc3339(*j.started_at)) : json(nullptr);
    o["finished_at"] = j.finished_at ? json(rfc3339(*j.finished_at)) : json(nullptr);
    o["strain"] = j.strain ? json(*j.strain) : json(nullptr);
    o["eta_s"] = j.eta_s ? json(*j.eta_s) : json(nullptr);
    o["step"] = j.step ? json(*j.step) : json(nullptr);
    o["planned_steps"] = j.planned_steps ? json(*j.planned_steps) : json(nullptr);
    o["stage"] = j.stage ? json(*j.stage) : json(nullptr);
    o["cancel_requested"] = j.cancel_requested;
    json idx = json::object();
    if (j.index.series) idx["series"] = *j.index.series;
    if (j.index.n) idx["n"] = *j.index.n;
    if (j.index.phi) idx["phi"] = *j.index.phi;
    if (j.index.gamma_o) idx["gamma_o"] = *j.index.gamma_o;
    if (j.index.condition) idx["condition"] = *j.index.condition;
    if (j.index.seed) idx["seed"] = *j.index.seed;
    if (j.index.label) idx["label"] = *j.index.label;
    o["index"] = idx;
    if (j.error_code && j.state != "succeeded") {
        o["error"] = {{"code", *j.error_code},
                      {"kind", j.error_kind.value_or("system")},
                      {"message", j.error_message.value_or("")}};
    } else {
        o["error"] = nullptr;
    }
    if (j.integrity_flag) o["integrity_flag"] = true;
    o["pinned"] = j.pinned_at.has_value();
    if (j.pinned_at) {
        o["pinned_by"] = j.pinned_by.value_or("");
        o["pinned_at"] = rfc3339(*j.pinned_at);
    }
    o["purged_at"] = j.purged_at ? json(rfc3339(*j.purged_at)) : json(nullptr);
    o["links"] = {{"self", "/v1/jobs/" + j.id},
                  {"events", "/v1/jobs/" + j.id + "/events"},
                  {"result", "/v1/results/" + j.id}};
    return o;
}

}  // namespace demlab::server::catalog
