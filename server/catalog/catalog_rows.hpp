#pragma once
// The statements every part of the catalog shares: reading a job row, recording events, the
// attempt bookkeeping and the attempt fence. Internal to server/catalog's translation units.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "catalog/db.hpp"
#include "catalog/types.hpp"

namespace demlab::server::catalog {

/// The columns of `jobs` in the order read_job reads them.
extern const char* const k_job_cols;

JobRow read_job(const Stmt& s);
void add_event(Db& db, const std::string& job_id, const std::string& type,
               const nlohmann::json& data);
/// A "state" event carrying the job id, the state and `extra`.
void state_event(Db& db, const std::string& job_id, const std::string& state,
                 const nlohmann::json& extra = nlohmann::json::object());
std::optional<std::string> job_state(Db& db, const std::string& id);
void close_attempt(Db& db, const std::string& id, int attempt, const std::string& outcome,
                   const std::optional<std::string>& code);
/// Attempts that the job itself used up: system errors and worker faults, not stops.
int charged_attempts(Db& db, const std::string& id);
/// True if `attempt` is the job's current attempt and it is still active (the fence).
bool fenced_ok(Db& db, const std::string& id, int attempt);

}  // namespace demlab::server::catalog
