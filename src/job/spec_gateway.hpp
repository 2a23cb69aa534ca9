#pragma once
// What a job is made from: a raw experiment request validated, canonicalised and hashed by
// demlab::spec, with its estimated cost, and campaigns expanded into experiments. The CLI
// (`demlab run`) and demlabd (POST /v1/jobs) both go through this one gateway; it is an
// interface only so that the router's unit tests can stand in for it.

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace demlab::job {

struct SpecCheck {
    std::optional<nlohmann::json> canonical;            ///< set when valid
    std::string hash;                                   ///< SHA-256 of the canonical form
    nlohmann::json problems = nlohmann::json::array();  ///< RFC 9457 objects
    /// What the job will cost (spec::estimate_job); -1 where a stand-in does not say.
    std::int64_t particles = -1, payload_bytes = -1;
};

class SpecGateway {
  public:
    virtual ~SpecGateway() = default;
    virtual SpecCheck load_experiment(const nlohmann::json& raw) = 0;
    /// Expands {"campaign": ...} into raw experiment specs; problems appended on error.
    virtual std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                        nlohmann::json& problems) = 0;
};

/// The gateway over demlab::spec.
std::unique_ptr<SpecGateway> make_spec_gateway();

}  // namespace demlab::job
