#include "spec/campaign.hpp"

#include <algorithm>
#include <string>

#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/schema_walk.hpp"
#include "spec/validate.hpp"

namespace demlab::spec {
namespace {

using json = nlohmann::json;

constexpr std::size_t k_max_reported_members = 10;

std::vector<std::string> split_path(const std::string& dotted) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    while (true) {
        const std::size_t dot = dotted.find('.', start);
        parts.push_back(
            dotted.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
        if (dot == std::string::npos) break;
        start = dot + 1;
    }
    return parts;
}

/// Sets `value` at a dotted path, creating objects; false when the path runs through a
/// non-object.
bool set_path(json& document, const std::string& dotted, const json& value) {
    json* node = &document;
    const std::vector<std::string> parts = split_path(dotted);
    for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
        if (!node->contains(parts[i])) (*node)[parts[i]] = json::object();
        node = &(*node)[parts[i]];
        if (!node->is_object()) return false;
    }
    (*node)[parts.back()] = value;
    return true;
}

}  // namespace

std::vector<Problem> validate_campaign(const json& request) {
    detail::WalkContext ctx;
    ctx.root = &request;
    return detail::schema_problems("campaign", request, ctx);
}

std::size_t campaign_size(const json& request) {
    const json& campaign = request.at("campaign");
    const json& sweep = campaign.at("sweep");
    if (campaign.value("mode", "product") == "zip") {
        return std::min(sweep.begin()->size(), max_campaign_members + 1);
    }
    std::size_t count = 1;
    for (const auto& [key, values] : sweep.items()) {
        count *= values.size();  // each factor <= 10000 and count <= 10001 before: no overflow
        if (count > max_campaign_members) return max_campaign_members + 1;
    }
    return count;
}

std::vector<json> expand_campaign(const json& request, std::vector<Problem>& errors) {
    std::vector<Problem> shape = validate_campaign(request);
    if (!shape.empty()) {
        errors.insert(errors.end(), shape.begin(), shape.end());
        return {};
    }
    const json& campaign = request["campaign"];
    const json& sweep = campaign["sweep"];
    const bool zip = campaign.value("mode", "product") == "zip";

    if (zip) {
        const std::string first_key = sweep.begin().key();
        const json& first_values = sweep.begin().value();
        for (const auto& [key, values] : sweep.items()) {
            if (values.size() == first_values.size()) continue;
            const std::string p = "/campaign/sweep/" + detail::escape_token(key);
            const std::string allowed =
                std::to_string(first_values.size()) + " values (as " + first_key + ")";
            errors.push_back(make_problem(codes::campaign_zip_lengths, p,
                                          p + ": " + std::to_string(values.size()) +
                                              " values, but mode zip needs every list as long as " +
                                              first_key + " (allowed " + allowed + ")",
                                          json(values.size()), allowed));
            return {};
        }
    }
    const std::size_t count = campaign_size(request);
    if (count > max_campaign_members) {
        const std::string allowed = "1.." + std::to_string(max_campaign_members) + " members";
        errors.push_back(make_problem(codes::campaign_too_large, "/campaign/sweep",
                                      "/campaign/sweep: expands to more than " +
                                          std::to_string(max_campaign_members) +
                                          " experiments (allowed " + allowed + ")",
                                      nullptr, allowed));
        return {};
    }

    std::vector<std::string> keys;
    std::vector<const json*> lists;
    for (const auto& [key, values] : sweep.items()) {
        keys.push_back(key);
        lists.push_back(&values);
    }
    std::vector<json> members;
    members.reserve(count);
    std::size_t invalid = 0;
    std::vector<std::size_t> digit(keys.size());
    for (std::size_t index = 0; index < count; ++index) {
        // Mixed-radix digits of index, the last key varying fastest (zip: all equal index).
        std::size_t rest = index;
        for (std::size_t k = keys.size(); k-- > 0;) {
            digit[k] = zip ? index : rest % lists[k]->size();
            if (!zip) rest /= lists[k]->size();
        }
        json member = campaign["base"];
        std::string assignment;
        for (std::size_t k = 0; k < keys.size(); ++k) {
            const json& value = (*lists[k])[digit[k]];
            if (!assignment.empty()) assignment += ", ";
            assignment += keys[k] + "=" + detail::value_text(value);
            if (!set_path(member, keys[k], value)) {
                const std::string p = "/campaign/sweep/" + detail::escape_token(keys[k]);
                const std::string allowed = "a dotted path through objects of the experiment";
                errors.push_back(make_problem(
                    codes::campaign_sweep_path, p,
                    p +
                        ": cannot be set because part of the path in campaign.base is not an "
                        "object (allowed " +
                        allowed + ")",
                    json(keys[k]), allowed));
                return {};
            }
        }
        std::vector<Problem> problems = validate_experiment(member);
        if (problems.empty()) {
            members.push_back(detail::canonical_from_valid(member));
            continue;
        }
        const Problem& first = problems.front();
        const std::string p = "/campaign/members/" + std::to_string(index) + first.pointer;
        Problem wrapped = make_problem(
            codes::campaign_member_invalid, p,
            "campaign member " + std::to_string(index) + " (" + assignment + "): " + first.detail,
            first.value, first.allowed);
        wrapped.errors = std::move(problems);
        errors.push_back(std::move(wrapped));
        if (++invalid == k_max_reported_members) break;
    }
    if (invalid > 0) return {};
    return members;
}

}  // namespace demlab::spec
