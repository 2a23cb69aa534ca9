#include "spec/schemas.hpp"

#include <map>
#include <stdexcept>
#include <string>
#include <utility>

namespace demlab::spec {
namespace detail {
extern const std::pair<std::string_view, std::string_view> embedded_schemas[];
extern const int embedded_schema_count;
}  // namespace detail

std::string_view schema_text(std::string_view name) {
    for (int i = 0; i < detail::embedded_schema_count; ++i) {
        if (detail::embedded_schemas[i].first == name) return detail::embedded_schemas[i].second;
    }
    throw std::out_of_range("demlab::spec: no embedded schema named '" + std::string(name) +
                            "' (allowed: experiment, campaign, job, problem)");
}

const nlohmann::json& schema_json(std::string_view name) {
    // Parsed once at first use; the map is immutable afterwards, so concurrent reads are safe.
    static const std::map<std::string, nlohmann::json, std::less<>> parsed = [] {
        std::map<std::string, nlohmann::json, std::less<>> m;
        for (int i = 0; i < detail::embedded_schema_count; ++i) {
            m.emplace(std::string(detail::embedded_schemas[i].first),
                      nlohmann::json::parse(detail::embedded_schemas[i].second));
        }
        return m;
    }();
    auto it = parsed.find(name);
    if (it == parsed.end()) {
        throw std::out_of_range("demlab::spec: no embedded schema named '" + std::string(name) +
                                "' (allowed: experiment, campaign, job, problem)");
    }
    return it->second;
}

}  // namespace demlab::spec
