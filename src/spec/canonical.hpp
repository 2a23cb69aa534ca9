#pragma once
// Canonical form and hash of an experiment spec: two requests that mean the same experiment get
// the same canonical form, the same canonical text and the same hash.
//
// Rules:
// - every default of the schema is filled, at all levels and inside the chosen one-of branch;
//   fields a series or a Series IV condition does not use are not filled (phi only for III/IV,
//   increment.sign only for conditions 1 and 3, ...); loading.rate and
//   numerics.time_step_fraction are not filled when accuracy is present;
// - fields of schema type "number" are stored as double (1 and 1.0 are the same; -0.0 becomes
//   0.0), fields of type "integer" as int64;
// - outputs.snapshots is a set and is sorted ascending;
// - keys are sorted by byte value: nlohmann::json's object type is a std::map<std::string, ...>,
//   so every nlohmann::json object is kept sorted (do not pass nlohmann::ordered_json).

#include <nlohmann/json.hpp>
#include <string>

#include "spec/problem.hpp"

namespace demlab::spec {

/// Canonical form of a valid experiment request. Throws SpecError (problem.hpp) with the problems
/// of validate_experiment when the request is invalid. Idempotent: canonicalizing a canonical
/// spec returns it unchanged; the result is itself valid.
nlohmann::json canonicalize_experiment(const nlohmann::json& request);

/// Compact canonical text: no whitespace, keys in byte order, strings escaped as by nlohmann
/// (UTF-8 kept), integers in decimal, doubles in shortest round-trip form (std::to_chars) with
/// ".0" appended when that form has neither '.' nor an exponent, so a double reads back as one.
std::string canonical_dump(const nlohmann::json& canonical);

/// SHA-256 (64 lower-case hex characters) of canonical_dump(canonical) without the later fields
/// that hold their defaults (drop_late_defaults): the job's identity.
std::string spec_hash(const nlohmann::json& canonical);

namespace detail {
/// canonicalize_experiment without the validation (precondition: request is valid).
nlohmann::json canonical_from_valid(const nlohmann::json& request);
}  // namespace detail

}  // namespace demlab::spec
