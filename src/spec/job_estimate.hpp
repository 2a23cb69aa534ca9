#pragma once
// What a job will cost, read from its canonical spec before it runs: the particles it simulates
// and the bytes its payload will take. A daemon refuses work beyond its limits at submission (a
// 422 naming the limit), instead of failing it after minutes of packing, or after the disk has
// filled: the densest outputs the schema allows wrote 4.6 GB at 1.4 % of a run.
//
// The payload is the sum of its datasets (docs/payload-format.md): per profile row 20 slice
// fields and 6 scalars, per time-series row 23 scalars, per snapshot 9 fields per particle, with
// void cells about 15 values per particle and contact forces 7 per contact (2 contacts per disk
// for these packings), 8 bytes each: within 6 % of the datasets of the Dec 2026 full-scale
// campaign's Series I-III files (HDF5's own metadata on top). An upper bound for Series IV: its
// increment writes at most one profile row per step, which the estimate (knowing no time step)
// does not cap.

#include <cstdint>
#include <nlohmann/json.hpp>

namespace demlab::spec {

struct JobEstimate {
    std::int64_t particles = 0;  ///< generated count, or the particles an import lists
    std::int64_t profile_rows = 0, timeseries_rows = 0, snapshots = 0;
    std::int64_t payload_bytes = 0;
};

/// `canonical` is a canonical experiment (canonicalize_experiment: every default filled).
/// Throws nlohmann::json::exception when it is not one.
JobEstimate estimate_job(const nlohmann::json& canonical);

}  // namespace demlab::spec
