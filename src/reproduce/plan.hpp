#pragma once
// The jobs of a reproduction: the paper's campaigns (Series II, III and IV) at one scale, expanded
// into canonical experiment specs, with the order in which they may run.

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "reproduce/scale.hpp"

namespace demlab::reproduce {

/// The label of the small-strain moduli runs (ScaleSettings::moduli_*): their jobs are listed
/// as series "moduli" and feed only the small-strain fit.
inline constexpr const char* kModuliLabel = "reproduce: small-strain moduli";

struct Job {
    std::string name;         ///< file stem of its payload, e.g. "III-n2-phi1-s1"
    std::string series_name;  ///< "assembly", "I", "II", "III", "IV" or "moduli"
    nlohmann::json spec;      ///< canonical experiment
    /// A job that must finish first: the one that generates this job's assembly into the cache
    /// (two jobs generating the same assembly at once would race on the cache entry), or, for a
    /// Series IV branch, the one that stores the uniform stage the branch starts from, or, for the
    /// job that stores a uniform stage, the one that stores the stage of the next smaller gamma_o
    /// (it continues that stage from its stored point). -1: none.
    int after = -1;
    /// particles × strain to run, in steps of the campaign's rate (ScaleSettings::inertial_number;
    /// a job loaded three times slower counts three times): a proxy of its cost. A Series IV
    /// branch runs its increment only, a stage's owner the stage from the next smaller gamma_o.
    double strain_work = 0.0;
};

struct Plan {
    ScaleSettings settings;
    std::vector<Job> jobs;
    [[nodiscard]] std::int64_t count(const std::string& series) const;
};

/// Throws std::runtime_error with the campaign's problems if a campaign does not expand (a bug
/// in the settings, not user input).
Plan make_plan(const ScaleSettings& settings);

/// The campaign requests the plan is expanded from (documented in the report).
std::vector<nlohmann::json> campaign_requests(const ScaleSettings& settings);

}  // namespace demlab::reproduce
