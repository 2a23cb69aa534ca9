#include "catalog/catalog_rows.hpp"

#include "catalog/catalog.hpp"
#include "common/util.hpp"

namespace demlab::server::catalog {

const char* const k_job_cols =
    "id, owner, state, priority, spec, spec_hash, campaign_id, series, n, phi, gamma_o, "
    "condition, seed, created_at, updated_at, started_at, finished_at, progress, strain, eta_s, "
    "particle_steps_per_s, step, planned_steps, stage, attempts, cancel_requested, error_code, "
    "error_kind, error_message, integrity_flag, revision, pinned_by, pinned_at, purged_at, label, "
    "(SELECT name FROM campaigns WHERE campaigns.id = jobs.campaign_id)";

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
    j.campaign_name = s.opt_text(35);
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
                 const nlohmann::json& extra) {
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

int charged_attempts(Db& db, const std::string& id) {
    auto s =
        db.prepare(std::string("SELECT count(*) FROM attempts WHERE job_id=? AND outcome IN ") +
                   k_charged_outcomes);
    s.bind(1, id);
    return s.step() ? static_cast<int>(s.i64(0)) : 0;
}

bool fenced_ok(Db& db, const std::string& id, int attempt) {
    auto s = db.prepare("SELECT attempts, state FROM jobs WHERE id=?");
    s.bind(1, id);
    if (!s.step()) return false;
    std::string st = s.text(1);
    return s.i64(0) == attempt && (st == "running" || st == "cancelling");
}

}  // namespace demlab::server::catalog
