#pragma once
// Campaigns (proto/schemas/campaign.schema.json): a base experiment and a sweep over some of its
// fields, expanded into one canonical experiment per combination.

#include <cstddef>
#include <nlohmann/json.hpp>
#include <vector>

#include "spec/problem.hpp"

namespace demlab::spec {

/// Most members a campaign may expand to.
inline constexpr std::size_t max_campaign_members = 10000;

/// Problems of the campaign request's own shape (empty = valid); its members are not checked.
std::vector<Problem> validate_campaign(const nlohmann::json& request);

/// Number of members the sweep of a shape-valid campaign expands to (product of the list
/// lengths, or the common length for "zip"); saturates at max_campaign_members + 1.
std::size_t campaign_size(const nlohmann::json& request);

/// Expands a campaign request into canonical experiments, in a fixed order: for "product" the
/// sweep keys in sorted order, the last varying fastest; for "zip" the i-th values together.
/// Each member is the base with every swept dotted path set (objects created as needed), then
/// validated and canonicalized. On any problem returns an empty vector and appends to `errors`:
/// the campaign's shape problems; demlab.validation.303 for zip lists of unequal length;
/// demlab.validation.301 above max_campaign_members; demlab.validation.304 when a path runs
/// through a non-object; or one demlab.validation.302 per invalid member (at most 10 reported)
/// with pointer "/campaign/members/<index><pointer in the member>", the member's first problem in
/// value/allowed/detail and all of its problems under `errors`.
std::vector<nlohmann::json> expand_campaign(const nlohmann::json& request,
                                            std::vector<Problem>& errors);

}  // namespace demlab::spec
