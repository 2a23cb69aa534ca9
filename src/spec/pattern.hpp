#pragma once
// Internal to demlab_spec: JSON Schema "pattern" matching (ECMA-262 regex, unanchored search).
// Its own translation unit because <regex> trips GCC 12 -Wmaybe-uninitialized false positives
// under the sanitizers (see CMakeLists.txt).

#include <string>

namespace demlab::spec::detail {

/// True when `pattern` matches somewhere in `text`. Throws std::regex_error on a bad pattern
/// (our schemas have none; a unit test exercises them all).
bool matches_pattern(const std::string& pattern, const std::string& text);

}  // namespace demlab::spec::detail
