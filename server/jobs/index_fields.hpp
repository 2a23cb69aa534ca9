#pragma once
// The catalog's listing columns of a job (series, n, phi, gamma_o, condition, seed, label), read
// from the typed spec (demlab::spec::parse_experiment) rather than by key name.

#include <nlohmann/json.hpp>

#include "catalog/types.hpp"

namespace demlab::server::jobs {

/// `canonical` is a canonical experiment (job::SpecCheck::canonical); throws spec::SpecError
/// otherwise.
catalog::IndexFields index_fields(const nlohmann::json& canonical);

}  // namespace demlab::server::jobs
