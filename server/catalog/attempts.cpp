// A job's attempts: claims, leases, progress, the fenced endings, and recovery at start.
#include "catalog/catalog.hpp"
#include "catalog/catalog_rows.hpp"
#include "common/log.hpp"
#include "common/util.hpp"
#include "spec/codes.hpp"

namespace demlab::server::catalog {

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
            nlohmann::json data = {
                {"job_id", id},       {"progress", std::clamp(p.fraction, 0.0, 1.0)},
                {"strain", p.strain}, {"eta_s", p.eta_s},
                {"step", p.step},     {"planned_steps", p.planned_steps},
                {"stage", p.stage}};
            if (p.gamma) data["gamma"] = *p.gamma;
            if (p.sigma21) data["sigma21"] = *p.sigma21;
            add_event(db, id, "progress", data);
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

}  // namespace demlab::server::catalog
