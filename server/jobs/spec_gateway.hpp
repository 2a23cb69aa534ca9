#pragma once
// The daemon's view of demlab::spec: validate + canonicalise + hash an experiment, expand a
// campaign. The real implementation forwards to src/spec; a permissive stand-in is used only in
// builds without that module (it accepts any JSON object and hashes its sorted dump).

#include <cstdint>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "catalog/types.hpp"

namespace demlab::server::jobs {

struct SpecCheck {
    std::optional<nlohmann::json> canonical;            ///< set when valid
    std::string hash;                                   ///< SHA-256 of the canonical form
    nlohmann::json problems = nlohmann::json::array();  ///< RFC 9457 objects
    /// What the job will cost (spec::estimate_job), -1 where unknown (the stand-in gateway).
    std::int64_t particles = -1, payload_bytes = -1;
};

class SpecGateway {
  public:
    virtual ~SpecGateway() = default;
    virtual SpecCheck load_experiment(const nlohmann::json& raw) = 0;
    /// Expands {"campaign": ...} into raw experiment specs; problems appended on error.
    virtual std::vector<nlohmann::json> expand_campaign(const nlohmann::json& raw,
                                                        nlohmann::json& problems) = 0;
    virtual bool is_real() const = 0;
};

/// The gateway for this build (src/spec when linked, else the stand-in).
std::unique_ptr<SpecGateway> make_spec_gateway();

/// Extracts the listing columns (series, n, phi, gamma_o, condition, seed) from a canonical
/// spec: each is the first key of that name found breadth-first, so it works whether the
/// schema nests them under "protocol"/"assembly" or keeps them at the top.
catalog::IndexFields index_fields(const nlohmann::json& canonical);

}  // namespace demlab::server::jobs
