#pragma once
// The durable state of demlabd: jobs, attempts with leases, events, campaigns, users,
// idempotency keys and result summaries in one SQLite file. Writes go through the single
// group-committing Writer; reads use pooled read-only connections.

#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include "catalog/types.hpp"
#include "catalog/writer.hpp"

namespace demlab::server::catalog {

struct StoredResponse {
    int status = 0;
    std::string body;
    std::string location;
};

struct SubmitRequest {
    std::string owner;
    std::vector<NewJob> jobs;
    std::optional<std::string> campaign_name;  ///< set for campaigns
    nlohmann::json campaign_body;
    std::optional<std::string> idempotency_key;
    std::string body_sha256;  ///< of the raw request body (idempotency comparison)
    bool force = false;       ///< skip the "already succeeded" shortcut
    bool dedupe_any_owner = true;
    int max_queued_per_user = 0;  ///< 0 = unlimited
    /// Builds the reply once ids are known (stored with the idempotency key).
    std::function<StoredResponse(const std::vector<std::string>& job_ids,
                                 const std::optional<std::string>& campaign_id,
                                 const std::optional<std::string>& existing_job)>
        make_response;
};

struct SubmitOutcome {
    enum class Kind { created, replayed, existing, idempotency_conflict, queue_full };
    Kind kind = Kind::created;
    StoredResponse response;
    std::vector<std::string> job_ids;
    std::int64_t queued_now = 0;  ///< queued jobs of the owner (for queue_full)
};

enum class CancelOutcome { not_found, forbidden, conflict, cancelled, cancelling, already };
enum class PinOutcome { not_found, forbidden, purged, changed, unchanged };

/// What a claimed job carries to the worker.
struct Claim {
    JobRow job;
    int attempt = 0;
};

/// The current attempt of a running or cancelling job (cluster executors adopt these).
struct ActiveAttempt {
    std::string job_id, owner, state, boot_id;
    int attempt = 0;
    std::optional<std::string> executor_ref;
    bool cancel_requested = false;
};

struct RecoveryReport {
    int requeued = 0, cancelled = 0, failed = 0;
};

/// Attempt outcomes that count against a job's crash budget (max_attempts): a system error
/// while the daemon stayed up, or a fault of the worker running it.
inline constexpr const char* k_charged_outcomes = "('failed','crashed')";

class Catalog {
  public:
    Catalog(const std::filesystem::path& db_file, WriterOptions options);

    // --- jobs ---
    SubmitOutcome submit(const SubmitRequest& req);
    std::optional<JobRow> get_job(const std::string& id);
    std::vector<JobRow> list_jobs(const JobFilter& f);
    CancelOutcome request_cancel(const std::string& id, const std::string& requester, bool admin);
    /// Claims the next queued job: round-robin over owners, then priority, then age. Owners in
    /// skip_owners (at their cluster cap) are passed over.
    std::optional<Claim> claim_next(const std::string& boot_id, std::int64_t lease_ms,
                                    const std::set<std::string>& skip_owners = {});
    /// Records where an attempt runs outside the daemon (e.g. "slurm:1234"); committed before
    /// return.
    void set_executor_ref(const std::string& id, int attempt, const std::string& ref);
    std::vector<ActiveAttempt> active_attempts();
    void post_progress(const std::string& id, int attempt, const ProgressRow& p, bool event);
    void renew_lease(const std::string& id, int attempt, std::int64_t lease_ms);
    /// Fenced by attempt: a stale attempt cannot finish a job. Returns false if fenced out.
    bool finish_success(const std::string& id, int attempt, const ResultRow& r);
    /// retry=true requeues when attempts < max_attempts (system errors), else fails.
    bool finish_failure(const std::string& id, int attempt, std::string_view error_code,
                        const std::string& kind, const std::string& message, bool retry,
                        int max_attempts);
    bool finish_cancelled(const std::string& id, int attempt);
    /// Drain: the runner checkpointed; the job goes back to the queue (or cancelled if a cancel
    /// was recorded meanwhile).
    bool requeue_interrupted(const std::string& id, int attempt, const std::string& reason);
    std::vector<std::string> cancelling_job_ids();
    /// Id and canonical spec of every job that will still run (queued or running), for what
    /// those jobs need kept on disk (a packing's generation checkpoint).
    std::vector<std::pair<std::string, std::string>> specs_to_run();
    void flag_integrity(const std::string& id);
    /// Startup reconciliation of work left by an earlier boot (see docs/api.md, "Recovery").
    /// Attempts the stop cut short are 'lost' and cost the job nothing (a kill -9, a power cut
    /// or a drain is the daemon's, not the job's), except those of `crashed` jobs, whose worker
    /// faulted (server/jobs/crash_record): they are 'crashed' and count against max_attempts
    /// with the attempts that failed with a system error.
    RecoveryReport recover(const std::string& boot_id, int max_attempts,
                           const std::set<std::string>& crashed);
    /// recover() after a stop no worker fault caused.
    RecoveryReport recover(const std::string& boot_id, int max_attempts);

    // --- pins and retention ---
    /// Pins (pin=true) or unpins a job; only its owner may. Pinning a purged job is refused.
    PinOutcome set_pin(const std::string& id, const std::string& requester, bool pin);
    /// Chooses up to `limit` unpinned, unpurged terminal jobs whose age at `now` (ms) exceeds
    /// the policy, marks them purged and returns them; the caller then deletes their files.
    std::vector<PurgedJob> mark_expired(const RetentionPolicy& policy, std::int64_t now,
                                        int limit = 500);

    // --- events ---
    std::vector<EventRow> events_after(const std::string& job_id, std::int64_t after_id, int limit);

    // --- results, campaigns ---
    std::optional<ResultRow> get_result(const std::string& job_id);
    std::optional<CampaignRow> get_campaign(const std::string& id);
    std::vector<std::pair<std::string, std::int64_t>> campaign_state_counts(const std::string& id);

    // --- users ---
    /// Adds `name` or re-issues its token; with a lifetime the token expires that long from now.
    void add_user(const std::string& name, const std::string& token_sha256, const std::string& role,
                  std::optional<std::int64_t> token_lifetime_ms = std::nullopt);
    bool revoke_user(const std::string& name);
    std::vector<UserRow> list_users();
    /// The active user of a token, expired or not (the caller tells an expired token apart).
    std::optional<UserRow> user_by_token_hash(const std::string& token_sha256);
    /// Replaces the token `old_sha256` of `name` by `new_sha256`, expiring one lifetime from now
    /// when the user has one. False when the old token is no longer the user's (a concurrent
    /// rotation or a revocation won).
    bool rotate_token(const std::string& name, const std::string& old_sha256,
                      const std::string& new_sha256);
    std::int64_t active_user_count();
    /// Bytes of the payloads `owner`'s jobs keep on disk (results not purged by retention).
    std::int64_t stored_bytes(const std::string& owner);

    // --- metrics / misc ---
    std::vector<std::pair<std::string, std::int64_t>> state_counts();
    /// A random per-catalog secret (created on first use) that signs page cursors.
    std::string cursor_secret();

    Writer& writer() { return writer_; }

  private:
    Writer writer_;
    ReadPool readers_;
    std::mutex rr_mu_;
    std::string last_owner_;  // round-robin position over owners (writer thread only)
    std::string secret_;
};

}  // namespace demlab::server::catalog
