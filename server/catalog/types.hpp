#pragma once
// Rows of the catalog as plain structs (no SQLite, no HTTP).

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace demlab::server::catalog {

/// Job states; terminal ones (succeeded, failed, cancelled) are never left.
inline constexpr const char* k_states[] = {"queued", "running",    "succeeded",
                                           "failed", "cancelling", "cancelled"};
bool is_state(const std::string& s);
bool is_terminal(const std::string& state);

/// Fields of a spec that listings filter on (extracted at submission).
struct IndexFields {
    std::optional<std::string> series;
    std::optional<std::int64_t> n;
    std::optional<double> phi;
    std::optional<double> gamma_o;
    std::optional<std::string> condition;
    std::optional<std::int64_t> seed;
    std::optional<std::string> label;  ///< the spec's free-text label, if any
};

/// A job to insert.
struct NewJob {
    nlohmann::json canonical_spec;
    std::string spec_hash;
    IndexFields index;
    int priority = 0;
};

struct JobRow {
    std::string id, owner, state;
    int priority = 0;
    std::string spec, spec_hash;
    std::optional<std::string> campaign_id;
    std::optional<std::string> campaign_name;  ///< the campaign's name, for people
    IndexFields index;
    std::int64_t created_at = 0, updated_at = 0;
    std::optional<std::int64_t> started_at, finished_at;
    double progress = 0;
    std::optional<double> strain, eta_s, particle_steps_per_s;
    std::optional<std::int64_t> step, planned_steps;
    std::optional<std::string> stage;
    int attempts = 0;
    bool cancel_requested = false;
    std::optional<std::string> error_code, error_kind, error_message;
    bool integrity_flag = false;
    std::int64_t revision = 0;
    std::optional<std::string> pinned_by;  ///< set while a user's pin protects the job
    std::optional<std::int64_t> pinned_at, purged_at;
};

struct ResultRow {
    std::string job_id;
    nlohmann::json summary;
    std::string payload_path;
    std::int64_t payload_size = 0;
    std::string payload_sha256;
    std::int64_t steps = 0;
    double wall_time_s = 0;
    std::string code_version;
    std::int64_t created_at = 0;
};

struct UserRow {
    std::string name, role;
    std::int64_t created_at = 0;
    std::optional<std::int64_t> revoked_at;
    std::optional<std::int64_t> expires_at;         ///< ms; the token is refused from then on
    std::optional<std::int64_t> token_lifetime_ms;  ///< what a rotation gives the new token
};

struct EventRow {
    std::int64_t id = 0;
    std::string job_id, type, data;
    std::int64_t created_at = 0;
};

struct CampaignRow {
    std::string id, owner;
    std::optional<std::string> name;
    nlohmann::json body;
    std::int64_t job_count = 0, created_at = 0;
};

/// Listing filters (all optional; AND-ed).
struct JobFilter {
    std::vector<std::string> states;  ///< OR-ed
    std::optional<std::string> owner, series, condition, campaign, label;
    std::optional<std::int64_t> n;
    std::optional<double> phi, gamma_o;
    std::optional<std::int64_t> created_after, created_before;  ///< ms, exclusive bounds
    bool ascending = false;
    /// Continue after this (created_at, id) in the sort order.
    std::optional<std::pair<std::int64_t, std::string>> after;
    int limit = 50;
};

/// Retention policy: files of terminal jobs older than these ages (by finished_at) are deleted;
/// an unset age keeps those jobs' files forever. Pinned jobs are never touched.
struct RetentionPolicy {
    std::optional<std::int64_t> failed_ms;     ///< failed and cancelled jobs
    std::optional<std::int64_t> succeeded_ms;  ///< succeeded jobs (payload; summary stays)
    bool active() const { return failed_ms || succeeded_ms; }
};

/// A job whose files retention just released (already marked purged in the catalog).
struct PurgedJob {
    std::string id, state;
    std::optional<std::string> payload_path;  ///< from the result row (succeeded jobs)
};

/// Progress as written by a worker.
struct ProgressRow {
    double fraction = 0, strain = 0, eta_s = 0, particle_steps_per_s = 0;
    std::int64_t step = 0, planned_steps = 0;
    std::string stage;
    /// γ and σ21 (p0) at the step: the live stress-strain curve, carried by the progress event
    /// only (the job's row keeps the latest sample's strain, not a curve).
    std::optional<double> gamma, sigma21;
};

}  // namespace demlab::server::catalog
