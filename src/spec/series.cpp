#include "spec/series.hpp"

#include <array>
#include <utility>

namespace demlab::spec {
namespace {
constexpr std::array<std::pair<Series, std::string_view>, 4> kNames{{
    {Series::I, "I"},
    {Series::II, "II"},
    {Series::III, "III"},
    {Series::IV, "IV"},
}};
}  // namespace

std::string_view to_string(Series s) {
    for (const auto& [id, name] : kNames)
        if (id == s) return name;
    return "?";
}

std::optional<Series> series_named(std::string_view name) {
    for (const auto& [id, n] : kNames)
        if (n == name) return id;
    return std::nullopt;
}

}  // namespace demlab::spec
