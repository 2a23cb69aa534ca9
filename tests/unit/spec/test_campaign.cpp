// Campaign expansion: counts and order (product, zip), member validation, limits.

#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <tuple>

#include "examples.hpp"
#include "spec/campaign.hpp"
#include "spec/canonical.hpp"
#include "spec/codes.hpp"

namespace demlab::spec {
namespace {

using nlohmann::json;
using ptr = json::json_pointer;

json campaign(json sweep, std::string mode = "product") {
    json base = {{"series", "III"}, {"seed", 1}, {"loading", {{"gamma_max", 0.01}}}};
    return {{"campaign", {{"name", "t"}, {"base", base}, {"sweep", sweep}, {"mode", mode}}}};
}

TEST(Campaign, ProductOrderLastKeyFastest) {
    std::vector<Problem> errors;
    const auto members =
        expand_campaign(campaign({{"loading.n", {1, 2, 3}}, {"loading.phi", {0.0, 1.0}}}), errors);
    ASSERT_TRUE(errors.empty());
    ASSERT_EQ(members.size(), 6u);
    // Sorted keys: loading.n, loading.phi; phi varies fastest.
    const int n[] = {1, 1, 2, 2, 3, 3};
    const double phi[] = {0, 1, 0, 1, 0, 1};
    for (std::size_t i = 0; i < 6; ++i) {
        EXPECT_EQ(members[i].at(ptr("/loading/n")), n[i]) << i;
        EXPECT_EQ(members[i].at(ptr("/loading/phi")), phi[i]) << i;
        EXPECT_EQ(members[i].at(ptr("/loading/gamma_max")), 0.01);
        EXPECT_EQ(members[i].at(ptr("/numerics/skin")), 0.1);  // canonical: defaults filled
    }
}

TEST(Campaign, ZipTakesTheIthValuesTogether) {
    std::vector<Problem> errors;
    const auto members = expand_campaign(
        campaign({{"loading.n", {1, 2, 3}}, {"seed", {10, 20, 30}}}, "zip"), errors);
    ASSERT_TRUE(errors.empty());
    ASSERT_EQ(members.size(), 3u);
    for (int i = 0; i < 3; ++i) {
        EXPECT_EQ(members[i].at(ptr("/loading/n")), i + 1);
        EXPECT_EQ(members[i].at("seed"), 10 * (i + 1));
    }
}

TEST(Campaign, SeriesIvExampleCoversEveryCombination) {
    std::vector<Problem> errors;
    const auto members = expand_campaign(
        test::read_json(test::examples_dir() / "valid" / "campaign_IV_gamma_o_condition_sign.json"),
        errors);
    ASSERT_TRUE(errors.empty());
    ASSERT_EQ(members.size(), 8u);
    std::set<std::tuple<double, int, int>> combos;
    for (const json& m : members) {
        combos.emplace(m.at(ptr("/loading/gamma_o")).get<double>(),
                       m.at(ptr("/loading/condition")).get<int>(),
                       m.at(ptr("/loading/increment/sign")).get<int>());
    }
    EXPECT_EQ(combos.size(), 8u);
}

TEST(Campaign, InvalidMemberIsNamedByIndexAndField) {
    std::vector<Problem> errors;
    const auto members = expand_campaign(campaign({{"loading.n", {4, 8, 100}}}), errors);
    EXPECT_TRUE(members.empty());
    ASSERT_EQ(errors.size(), 1u);
    const Problem& p = errors[0];
    EXPECT_EQ(p.code, codes::campaign_member_invalid);
    EXPECT_EQ(p.pointer, "/campaign/members/2/loading/n");
    EXPECT_EQ(p.allowed, "1..64");
    EXPECT_EQ(p.value, 100);
    EXPECT_EQ(p.detail.find("campaign member 2 (loading.n=100): /loading/n: 100 is above"), 0u)
        << p.detail;
    ASSERT_EQ(p.errors.size(), 1u);
    EXPECT_EQ(p.errors[0].code, codes::above_maximum);
    EXPECT_EQ(p.errors[0].pointer, "/loading/n");
    EXPECT_TRUE(json(p).at("errors").is_array());
}

TEST(Campaign, AtMostTenInvalidMembersAreReported) {
    std::vector<Problem> errors;
    json values = json::array();
    for (int n = 100; n < 120; ++n) values.push_back(n);
    (void)expand_campaign(campaign({{"loading.n", values}}), errors);
    EXPECT_EQ(errors.size(), 10u);
}

TEST(Campaign, SizeLimit) {
    json seeds = json::array();
    for (int s = 0; s < 100; ++s) seeds.push_back(s);
    json ns = json::array();
    for (int n = 1; n <= 50; ++n) ns.push_back(n);
    json phis = json::array();
    for (int k = 0; k < 2; ++k) phis.push_back(0.1 * k);
    EXPECT_EQ(campaign_size(campaign({{"seed", seeds}, {"loading.n", ns}, {"loading.phi", phis}})),
              max_campaign_members);  // exactly 10000 is allowed
    phis.push_back(0.2);
    const json too_large = campaign({{"seed", seeds}, {"loading.n", ns}, {"loading.phi", phis}});
    EXPECT_EQ(campaign_size(too_large), max_campaign_members + 1);
    std::vector<Problem> errors;
    EXPECT_TRUE(expand_campaign(too_large, errors).empty());
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_EQ(errors[0].code, codes::campaign_too_large);
    EXPECT_EQ(errors[0].pointer, "/campaign/sweep");
    EXPECT_EQ(errors[0].allowed, "1..10000 members");
}

TEST(Campaign, ShapeErrors) {
    json c = campaign({{"Loading.N", {1}}});
    c["campaign"].erase("name");
    c["campaign"]["mode"] = "cartesian";
    std::vector<Problem> errors;
    EXPECT_TRUE(expand_campaign(c, errors).empty());
    auto has = [&](std::string_view code, const std::string& pointer) {
        return std::any_of(errors.begin(), errors.end(), [&](const Problem& p) {
            return p.code == code && p.pointer == pointer;
        });
    };
    EXPECT_TRUE(has(codes::required_missing, "/campaign/name"));
    EXPECT_TRUE(has(codes::value_not_allowed, "/campaign/mode"));
    EXPECT_TRUE(has(codes::string_format, "/campaign/sweep/Loading.N"));
    EXPECT_EQ(errors.size(), 3u);

    errors.clear();
    EXPECT_TRUE(expand_campaign(campaign(json::object()), errors).empty());
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_EQ(errors[0].code, codes::item_count);
    EXPECT_EQ(errors[0].pointer, "/campaign/sweep");
}

TEST(Campaign, ZipListsMustHaveEqualLengths) {
    std::vector<Problem> errors;
    EXPECT_TRUE(
        expand_campaign(campaign({{"loading.n", {1, 2}}, {"seed", {1, 2, 3}}}, "zip"), errors)
            .empty());
    ASSERT_EQ(errors.size(), 1u);
    EXPECT_EQ(errors[0].code, codes::campaign_zip_lengths);
    EXPECT_EQ(errors[0].pointer, "/campaign/sweep/seed");
}

TEST(Campaign, SweepCreatesMissingObjects) {
    json c = campaign({{"loading.n", {2}}, {"numerics.body_force.zeta", {0.5, 1.5}}});
    std::vector<Problem> errors;
    const auto members = expand_campaign(c, errors);
    ASSERT_TRUE(errors.empty());
    ASSERT_EQ(members.size(), 2u);
    EXPECT_EQ(members[1].at(ptr("/numerics/body_force/zeta")), 1.5);
    EXPECT_EQ(members[1].at(ptr("/numerics/body_force/omega_c")), 0.5);
}

}  // namespace
}  // namespace demlab::spec
