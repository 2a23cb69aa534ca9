#include "spec/pattern.hpp"

#include <regex>

namespace demlab::spec::detail {

bool matches_pattern(const std::string& pattern, const std::string& text) {
    const std::regex re(pattern, std::regex::ECMAScript);
    return std::regex_search(text, re);
}

}  // namespace demlab::spec::detail
