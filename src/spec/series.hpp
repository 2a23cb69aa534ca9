#pragma once
// The series a request names, by the names the schema allows (`series`: "I" … "IV"). What each
// series does is said once, in its plan (src/protocol/series.hpp); this is only its identity.

#include <optional>
#include <string_view>

namespace demlab::spec {

enum class Series { I, II, III, IV };

/// "I", "II", "III", "IV".
std::string_view to_string(Series s);
/// The series of that name, or nullopt.
std::optional<Series> series_named(std::string_view name);

}  // namespace demlab::spec
