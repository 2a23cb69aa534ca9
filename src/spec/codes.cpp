#include "spec/codes.hpp"

#include <array>

namespace demlab::spec::codes {
namespace {

constexpr std::array k_catalogue = {
    CodeInfo{malformed_json, 400, "Malformed JSON"},
    CodeInfo{unsupported_media_type, 415, "Unsupported content type"},
    CodeInfo{body_too_large, 413, "Request body too large"},
    CodeInfo{bad_query_parameter, 400, "Bad query parameter"},
    CodeInfo{method_not_allowed, 405, "Method not allowed"},
    CodeInfo{not_acceptable, 406, "Not acceptable"},
    CodeInfo{request_timeout, 408, "Request timeout"},
    CodeInfo{header_too_large, 431, "Request header too large"},
    CodeInfo{range_not_satisfiable, 416, "Range not satisfiable"},
    CodeInfo{malformed_http, 400, "Malformed HTTP request"},

    CodeInfo{wrong_type, 422, "Wrong type"},
    CodeInfo{required_missing, 422, "Required field missing"},
    CodeInfo{below_minimum, 422, "Value below the minimum"},
    CodeInfo{above_maximum, 422, "Value above the maximum"},
    CodeInfo{value_not_allowed, 422, "Value not allowed"},
    CodeInfo{unknown_field, 422, "Unknown field"},
    CodeInfo{choice_missing, 422, "No choice given"},
    CodeInfo{choice_ambiguous, 422, "More than one choice given"},
    CodeInfo{string_length, 422, "String length out of range"},
    CodeInfo{string_format, 422, "String format not matched"},
    CodeInfo{item_count, 422, "Number of items out of range"},
    CodeInfo{duplicate_items, 422, "Duplicate items"},
    CodeInfo{schema_violation, 422, "Schema violation"},
    CodeInfo{field_not_for_series, 422, "Field not used by this series"},
    CodeInfo{field_required_for_series, 422, "Field required by this series"},
    CodeInfo{field_not_for_condition, 422, "Field not used by this increment condition"},
    CodeInfo{diameter_order, 422, "d_min not below d_max"},
    CodeInfo{snapshot_beyond_loading, 422, "Snapshot strain beyond the loading"},
    CodeInfo{field_not_with_accuracy, 422, "Field chosen by the accuracy target"},
    CodeInfo{void_cells_without_snapshots, 422, "Void cells without snapshots"},
    CodeInfo{campaign_too_large, 422, "Campaign too large"},
    CodeInfo{campaign_member_invalid, 422, "Campaign member invalid"},
    CodeInfo{campaign_zip_lengths, 422, "Zip sweep lists of different lengths"},
    CodeInfo{campaign_sweep_path, 422, "Sweep path cannot be set"},
    CodeInfo{import_unreadable, 422, "Imported assembly unreadable"},
    CodeInfo{stored_assembly_unknown, 422, "Stored assembly unknown"},
    CodeInfo{cell_too_small, 422, "Cell too small for the shear"},

    CodeInfo{auth_missing, 401, "Credentials missing"},
    CodeInfo{auth_invalid, 401, "Credentials invalid"},
    CodeInfo{forbidden, 403, "Forbidden"},
    CodeInfo{not_found, 404, "Not found"},
    CodeInfo{conflict, 409, "Conflict with the resource state"},
    CodeInfo{gone, 410, "Gone"},
    CodeInfo{precondition_failed, 412, "Precondition failed"},
    CodeInfo{idempotency_key_reused, 422, "Idempotency key reused with another request"},
    CodeInfo{queue_full, 503, "Queue full"},
    CodeInfo{too_many_particles, 422, "Too many particles"},
    CodeInfo{too_many_steps, 422, "Too many steps"},
    CodeInfo{rate_limited, 429, "Too many requests"},
    CodeInfo{quota_exceeded, 429, "Quota exceeded"},
    CodeInfo{too_many_connections, 503, "Too many connections"},
    CodeInfo{wall_time_exceeded, 422, "Wall time exceeded"},
    CodeInfo{payload_too_large, 422, "Payload too large"},

    CodeInfo{unstable_time_step, 422, "Unstable time step"},
    CodeInfo{servo_failure, 422, "Stress servo failed"},
    CodeInfo{blow_up, 422, "Simulation blew up"},
    CodeInfo{compaction_failed, 422, "Compaction did not converge"},
    CodeInfo{body_force_failure, 422, "Body-force controller failed"},

    CodeInfo{io_error, 500, "I/O error"},
    CodeInfo{internal_error, 500, "Internal error"},
    CodeInfo{unavailable, 503, "Service unavailable"},
    CodeInfo{checkpoint_invalid, 500, "Checkpoint invalid"},
    CodeInfo{out_of_memory, 500, "Out of memory"},
    CodeInfo{payload_integrity, 500, "Payload integrity check failed"},
    CodeInfo{lost_in_restarts, 500, "Lost in daemon restarts"},
    CodeInfo{not_in_build, 501, "Not available in this build"},
    CodeInfo{cluster_submit_failed, 500, "Cluster submission failed"},
    CodeInfo{cluster_job_lost, 500, "Cluster job lost"},
};

}  // namespace

std::span<const CodeInfo> catalogue() { return k_catalogue; }

const CodeInfo* find(std::string_view code) {
    for (const CodeInfo& info : k_catalogue) {
        if (info.code == code) return &info;
    }
    return nullptr;
}

}  // namespace demlab::spec::codes
