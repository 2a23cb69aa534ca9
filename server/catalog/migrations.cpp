#include "catalog/migrations.hpp"

#include "catalog/db.hpp"

namespace demlab::server::catalog {

const std::vector<std::string>& migrations() {
    static const std::vector<std::string> all = {
        // 1: initial schema.
        R"sql(
CREATE TABLE users(
  name TEXT PRIMARY KEY,
  token_sha256 TEXT NOT NULL UNIQUE,
  role TEXT NOT NULL CHECK (role IN ('user','admin')),
  created_at INTEGER NOT NULL,
  revoked_at INTEGER);
CREATE TABLE campaigns(
  id TEXT PRIMARY KEY,
  owner TEXT NOT NULL,
  name TEXT,
  body TEXT NOT NULL,
  job_count INTEGER NOT NULL,
  created_at INTEGER NOT NULL);
CREATE TABLE jobs(
  id TEXT PRIMARY KEY,
  owner TEXT NOT NULL,
  state TEXT NOT NULL CHECK (state IN
    ('queued','running','succeeded','failed','cancelling','cancelled')),
  priority INTEGER NOT NULL DEFAULT 0,
  spec TEXT NOT NULL,
  spec_hash TEXT NOT NULL,
  campaign_id TEXT REFERENCES campaigns(id),
  series TEXT, n INTEGER, phi REAL, gamma_o REAL, condition TEXT, seed INTEGER,
  created_at INTEGER NOT NULL,
  started_at INTEGER, finished_at INTEGER, updated_at INTEGER NOT NULL,
  progress REAL NOT NULL DEFAULT 0, strain REAL, eta_s REAL, step INTEGER, planned_steps INTEGER,
  stage TEXT, particle_steps_per_s REAL,
  attempts INTEGER NOT NULL DEFAULT 0,
  cancel_requested INTEGER NOT NULL DEFAULT 0,
  error_code TEXT, error_kind TEXT, error_message TEXT,
  integrity_flag INTEGER NOT NULL DEFAULT 0,
  revision INTEGER NOT NULL DEFAULT 1);
CREATE INDEX jobs_owner_state_created ON jobs(owner, state, created_at, id);
CREATE INDEX jobs_state_created ON jobs(state, created_at, id);
CREATE INDEX jobs_created ON jobs(created_at, id);
CREATE INDEX jobs_hash ON jobs(spec_hash, state);
CREATE INDEX jobs_campaign ON jobs(campaign_id);
CREATE TABLE attempts(
  job_id TEXT NOT NULL REFERENCES jobs(id),
  n INTEGER NOT NULL,
  boot_id TEXT NOT NULL,
  lease_expires_at INTEGER NOT NULL,
  started_at INTEGER NOT NULL,
  ended_at INTEGER,
  outcome TEXT,
  error_code TEXT,
  PRIMARY KEY (job_id, n));
CREATE TABLE events(
  id INTEGER PRIMARY KEY AUTOINCREMENT,
  job_id TEXT NOT NULL,
  type TEXT NOT NULL,
  data TEXT NOT NULL,
  created_at INTEGER NOT NULL);
CREATE INDEX events_job ON events(job_id, id);
CREATE TABLE idempotency(
  owner TEXT NOT NULL,
  key TEXT NOT NULL,
  body_sha256 TEXT NOT NULL,
  status INTEGER NOT NULL,
  response TEXT NOT NULL,
  location TEXT,
  created_at INTEGER NOT NULL,
  PRIMARY KEY (owner, key));
CREATE TABLE results(
  job_id TEXT PRIMARY KEY REFERENCES jobs(id),
  summary TEXT NOT NULL,
  payload_path TEXT NOT NULL,
  payload_size INTEGER NOT NULL,
  payload_sha256 TEXT NOT NULL,
  steps INTEGER,
  wall_time_s REAL,
  code_version TEXT,
  created_at INTEGER NOT NULL);
CREATE TABLE assemblies(
  hash TEXT PRIMARY KEY,
  metadata TEXT NOT NULL,
  seen_at INTEGER NOT NULL);
CREATE TABLE meta(key TEXT PRIMARY KEY, value TEXT NOT NULL);
)sql",
        // 2: pins and retention. pinned_by/pinned_at: a user's pin (retention never touches a
        // pinned job); purged_at: when retention deleted the job's files (payload, checkpoint).
        R"sql(
ALTER TABLE jobs ADD COLUMN pinned_by TEXT;
ALTER TABLE jobs ADD COLUMN pinned_at INTEGER;
ALTER TABLE jobs ADD COLUMN purged_at INTEGER;
CREATE INDEX jobs_retention ON jobs(state, finished_at)
  WHERE pinned_at IS NULL AND purged_at IS NULL;
)sql",
        // 3: cluster executors. executor_ref names the attempt outside demlabd ("slurm:1234"),
        // so a restarted daemon reconciles with the scheduler instead of rerunning the job.
        R"sql(
ALTER TABLE attempts ADD COLUMN executor_ref TEXT;
)sql",
        // 4: queued jobs per owner, kept by triggers on every change of a job's state. The
        // submit quota and the fair-share scheduler read it instead of counting the queue, whose
        // cost grew with its length (a count over 10,000 queued jobs per submission).
        R"sql(
CREATE TABLE queued_counts(owner TEXT PRIMARY KEY, n INTEGER NOT NULL) WITHOUT ROWID;
INSERT INTO queued_counts(owner, n)
  SELECT owner, count(*) FROM jobs WHERE state='queued' GROUP BY owner;
CREATE TRIGGER jobs_queued_insert AFTER INSERT ON jobs WHEN NEW.state='queued' BEGIN
  INSERT INTO queued_counts(owner, n) VALUES (NEW.owner, 1)
    ON CONFLICT(owner) DO UPDATE SET n=n+1;
END;
CREATE TRIGGER jobs_queued_update AFTER UPDATE OF state, owner ON jobs
  WHEN (OLD.state='queued' OR NEW.state='queued')
   AND (OLD.state IS NOT NEW.state OR OLD.owner IS NOT NEW.owner) BEGIN
  UPDATE queued_counts SET n=n-1 WHERE owner=OLD.owner AND OLD.state='queued';
  INSERT INTO queued_counts(owner, n) SELECT NEW.owner, 1 WHERE NEW.state='queued'
    ON CONFLICT(owner) DO UPDATE SET n=n+1;
END;
CREATE TRIGGER jobs_queued_delete AFTER DELETE ON jobs WHEN OLD.state='queued' BEGIN
  UPDATE queued_counts SET n=n-1 WHERE owner=OLD.owner;
END;
-- Two indexes that every submission wrote to no purpose: retention looks only at finished
-- jobs, and a single experiment has no campaign. Fewer pages per commit, less to fsync.
DROP INDEX jobs_retention;
CREATE INDEX jobs_retention ON jobs(state, finished_at)
  WHERE pinned_at IS NULL AND purged_at IS NULL AND finished_at IS NOT NULL;
DROP INDEX jobs_campaign;
CREATE INDEX jobs_campaign ON jobs(campaign_id) WHERE campaign_id IS NOT NULL;
)sql",
        // 5: the spec's label as a listing column, so `GET /v1/jobs?label=` filters in SQL.
        R"sql(
ALTER TABLE jobs ADD COLUMN label TEXT;
UPDATE jobs SET label = json_extract(spec, '$.label')
  WHERE json_valid(spec) AND json_type(spec, '$.label') = 'text';
CREATE INDEX jobs_label ON jobs(label) WHERE label IS NOT NULL;
)sql",
        // 6: tokens that expire. The lifetime is kept so that a rotation (POST
        // /v1/tokens/rotate) gives the new token as long as the admin gave the first.
        R"sql(
ALTER TABLE users ADD COLUMN expires_at INTEGER;
ALTER TABLE users ADD COLUMN token_lifetime_ms INTEGER;
)sql",
    };
    return all;
}

int schema_version(Db& db) {
    db.exec("CREATE TABLE IF NOT EXISTS schema_version(version INTEGER NOT NULL)");
    auto st = db.prepare("SELECT version FROM schema_version LIMIT 1");
    return st.step() ? static_cast<int>(st.i64(0)) : 0;
}

int migrate(Db& db) {
    int v = schema_version(db);
    const auto& all = migrations();
    if (v > static_cast<int>(all.size())) {
        throw DbError(0, "catalog schema version " + std::to_string(v) +
                             " is newer than this demlabd supports (" + std::to_string(all.size()) +
                             ")");
    }
    for (int next = v + 1; next <= static_cast<int>(all.size()); ++next) {
        db.exec("BEGIN IMMEDIATE");
        try {
            db.exec(all[static_cast<std::size_t>(next - 1)]);
            db.exec("DELETE FROM schema_version");
            db.exec("INSERT INTO schema_version(version) VALUES (" + std::to_string(next) + ")");
            db.exec("COMMIT");
        } catch (...) {
            db.exec("ROLLBACK");
            throw;
        }
    }
    return static_cast<int>(all.size());
}

}  // namespace demlab::server::catalog
