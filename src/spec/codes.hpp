#pragma once
// Stable error codes of proto/problems.md (the table there is the reference; a unit test checks
// that this catalogue and the table agree).

#include <span>
#include <string_view>

namespace demlab::spec::codes {

/// One catalogue entry: the stable code, its HTTP status and its fixed title.
struct CodeInfo {
    std::string_view code;
    int status;
    std::string_view title;
};

// request: the HTTP body could not be taken as a request at all
inline constexpr std::string_view malformed_json = "demlab.request.001";
inline constexpr std::string_view unsupported_media_type = "demlab.request.002";
inline constexpr std::string_view body_too_large = "demlab.request.003";
inline constexpr std::string_view bad_query_parameter = "demlab.request.004";
inline constexpr std::string_view method_not_allowed = "demlab.request.005";
inline constexpr std::string_view not_acceptable = "demlab.request.006";
inline constexpr std::string_view request_timeout = "demlab.request.007";        // daemon
inline constexpr std::string_view header_too_large = "demlab.request.008";       // daemon
inline constexpr std::string_view range_not_satisfiable = "demlab.request.009";  // daemon
inline constexpr std::string_view malformed_http = "demlab.request.010";         // daemon

// validation: schema rules
inline constexpr std::string_view wrong_type = "demlab.validation.101";
inline constexpr std::string_view required_missing = "demlab.validation.102";
inline constexpr std::string_view below_minimum = "demlab.validation.103";
inline constexpr std::string_view above_maximum = "demlab.validation.104";
inline constexpr std::string_view value_not_allowed = "demlab.validation.105";
inline constexpr std::string_view unknown_field = "demlab.validation.106";
inline constexpr std::string_view choice_missing = "demlab.validation.107";
inline constexpr std::string_view choice_ambiguous = "demlab.validation.108";
inline constexpr std::string_view string_length = "demlab.validation.109";
inline constexpr std::string_view string_format = "demlab.validation.110";
inline constexpr std::string_view item_count = "demlab.validation.111";
inline constexpr std::string_view duplicate_items = "demlab.validation.112";
inline constexpr std::string_view schema_violation = "demlab.validation.119";
// validation: rules between fields
inline constexpr std::string_view field_not_for_series = "demlab.validation.201";
inline constexpr std::string_view field_required_for_series = "demlab.validation.202";
inline constexpr std::string_view field_not_for_condition = "demlab.validation.203";
inline constexpr std::string_view diameter_order = "demlab.validation.204";
inline constexpr std::string_view snapshot_beyond_loading = "demlab.validation.205";
inline constexpr std::string_view field_not_with_accuracy = "demlab.validation.206";
inline constexpr std::string_view void_cells_without_snapshots = "demlab.validation.207";
// validation: campaigns
inline constexpr std::string_view campaign_too_large = "demlab.validation.301";
inline constexpr std::string_view campaign_member_invalid = "demlab.validation.302";
inline constexpr std::string_view campaign_zip_lengths = "demlab.validation.303";
inline constexpr std::string_view campaign_sweep_path = "demlab.validation.304";
// validation: checks that need the store or the file content (done by the runner/server)
inline constexpr std::string_view import_unreadable = "demlab.validation.401";
inline constexpr std::string_view stored_assembly_unknown = "demlab.validation.402";
inline constexpr std::string_view cell_too_small = "demlab.validation.403";

// service (daemon): auth
inline constexpr std::string_view auth_missing = "demlab.auth.001";
inline constexpr std::string_view auth_invalid = "demlab.auth.002";
inline constexpr std::string_view forbidden = "demlab.auth.003";
// service: resources
inline constexpr std::string_view not_found = "demlab.resource.001";
inline constexpr std::string_view conflict = "demlab.resource.002";
inline constexpr std::string_view gone = "demlab.resource.003";
inline constexpr std::string_view precondition_failed = "demlab.resource.004";
inline constexpr std::string_view idempotency_key_reused = "demlab.resource.005";
// service: limits
inline constexpr std::string_view queue_full = "demlab.limits.001";
inline constexpr std::string_view too_many_particles = "demlab.limits.002";
inline constexpr std::string_view too_many_steps = "demlab.limits.003";
inline constexpr std::string_view rate_limited = "demlab.limits.004";
inline constexpr std::string_view quota_exceeded = "demlab.limits.005";
inline constexpr std::string_view too_many_connections = "demlab.limits.006";
inline constexpr std::string_view wall_time_exceeded = "demlab.limits.007";
inline constexpr std::string_view payload_too_large = "demlab.limits.008";

// numerics: a run stopped because the simulation went wrong (user error: not retried)
inline constexpr std::string_view unstable_time_step = "demlab.numerics.001";
inline constexpr std::string_view servo_failure = "demlab.numerics.002";
inline constexpr std::string_view blow_up = "demlab.numerics.003";
inline constexpr std::string_view compaction_failed = "demlab.numerics.004";
inline constexpr std::string_view body_force_failure = "demlab.numerics.005";

// system: not the user's fault (may be retried)
inline constexpr std::string_view io_error = "demlab.system.001";
inline constexpr std::string_view internal_error = "demlab.system.002";
inline constexpr std::string_view unavailable = "demlab.system.003";
inline constexpr std::string_view checkpoint_invalid = "demlab.system.004";
inline constexpr std::string_view out_of_memory = "demlab.system.005";
inline constexpr std::string_view payload_integrity = "demlab.system.006";      // daemon
inline constexpr std::string_view lost_in_restarts = "demlab.system.007";       // daemon
inline constexpr std::string_view not_in_build = "demlab.system.008";           // daemon
inline constexpr std::string_view cluster_submit_failed = "demlab.system.009";  // daemon, slurm
inline constexpr std::string_view cluster_job_lost = "demlab.system.010";       // daemon, slurm

/// Every code with its status and title, in the order of proto/problems.md.
std::span<const CodeInfo> catalogue();

/// The entry of a code, or nullptr when the code is not in the catalogue.
const CodeInfo* find(std::string_view code);

}  // namespace demlab::spec::codes
