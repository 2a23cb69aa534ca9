#pragma once
// Reading query parameters and headers: strict numbers, and the 400 that names what was wrong.

#include <cstdint>
#include <optional>
#include <string>

#include "api/http_types.hpp"

namespace demlab::server::api {

/// 400 demlab.request: parameter `name` had `value`; `allowed` says what it may be.
Response bad_param(const std::string& name, const std::string& value, const std::string& allowed);
/// The whole string as a decimal integer, or nothing (no sign games, no trailing text).
std::optional<std::int64_t> to_int(const std::string& s);
/// The whole string as a finite double, or nothing.
std::optional<double> to_double(const std::string& s);

}  // namespace demlab::server::api
