#include "api/query_params.hpp"

#include <charconv>
#include <cmath>

#include "api/problem.hpp"
#include "spec/codes.hpp"

namespace demlab::server::api {

Response bad_param(const std::string& name, const std::string& value, const std::string& allowed) {
    return problem(400, spec::codes::bad_query_parameter, "Invalid query parameter",
                   "parameter '" + name + "' = '" + value + "' is invalid; allowed: " + allowed,
                   {{"parameter", name}, {"value", value}, {"allowed", allowed}});
}

std::optional<std::int64_t> to_int(const std::string& s) {
    std::int64_t v = 0;
    auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
    if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
    return v;
}

std::optional<double> to_double(const std::string& s) {
    if (s.empty()) return std::nullopt;
    try {
        std::size_t pos = 0;
        double v = std::stod(s, &pos);
        if (pos != s.size() || !std::isfinite(v)) return std::nullopt;
        return v;
    } catch (...) {
        return std::nullopt;
    }
}

}  // namespace demlab::server::api
