// Every example in proto/examples/ behaves as documented: valid ones validate, canonicalise
// idempotently and expand; invalid ones give their expected code at their expected pointer.

#include <gtest/gtest.h>

#include <algorithm>
#include <set>

#include "examples.hpp"
#include "spec/campaign.hpp"
#include "spec/canonical.hpp"
#include "spec/codes.hpp"
#include "spec/validate.hpp"

namespace demlab::spec {
namespace {

using nlohmann::json;
using test::example_files;
using test::is_campaign;
using test::read_json;
using test::read_text;

std::string describe(const std::vector<Problem>& problems) {
    std::string s;
    for (const auto& p : problems) s += "\n  " + p.code + " " + p.pointer + ": " + p.detail;
    return s;
}

TEST(Examples, ThereIsOneValidExamplePerSeriesAndCampaignKind) {
    std::set<std::string> series;
    int campaigns = 0;
    for (const auto& path : example_files("valid")) {
        const json request = read_json(path);
        if (is_campaign(request)) {
            ++campaigns;
        } else {
            series.insert(request.at("series").get<std::string>());
        }
    }
    EXPECT_EQ(series, (std::set<std::string>{"I", "II", "III", "IV"}));
    EXPECT_GE(campaigns, 2);
}

TEST(Examples, ValidExperimentsValidateAndCanonicaliseIdempotently) {
    int count = 0;
    for (const auto& path : example_files("valid")) {
        const json request = read_json(path);
        if (is_campaign(request)) continue;
        ++count;
        SCOPED_TRACE(path.filename().string());
        const std::vector<Problem> problems = validate_experiment(request);
        EXPECT_TRUE(problems.empty()) << describe(problems);
        const json once = canonicalize_experiment(request);
        const json twice = canonicalize_experiment(once);
        EXPECT_EQ(once, twice);
        EXPECT_EQ(canonical_dump(once), canonical_dump(twice));
        EXPECT_TRUE(validate_experiment(once).empty());
        // The canonical text reads back to the same canonical form.
        EXPECT_EQ(canonicalize_experiment(json::parse(canonical_dump(once))), once);
    }
    EXPECT_GE(count, 4);
}

TEST(Examples, ValidCampaignsExpandToValidCanonicalMembers) {
    int count = 0;
    for (const auto& path : example_files("valid")) {
        const json request = read_json(path);
        if (!is_campaign(request)) continue;
        ++count;
        SCOPED_TRACE(path.filename().string());
        std::vector<Problem> errors;
        const std::vector<json> members = expand_campaign(request, errors);
        EXPECT_TRUE(errors.empty()) << describe(errors);
        ASSERT_FALSE(members.empty());
        EXPECT_EQ(members.size(), campaign_size(request));
        std::set<std::string> hashes;
        for (const json& member : members) {
            EXPECT_EQ(canonicalize_experiment(member), member);
            hashes.insert(spec_hash(member));
        }
        EXPECT_EQ(hashes.size(), members.size()) << "members must be distinct experiments";
    }
    EXPECT_GE(count, 2);
}

TEST(Examples, InvalidExamplesGiveTheirExpectedCodeAndPointer) {
    const auto files = example_files("invalid");
    EXPECT_GE(files.size(), 12u);
    for (const auto& path : files) {
        SCOPED_TRACE(path.filename().string());
        auto expected_path = path;
        expected_path.replace_extension(".expected.json");
        ASSERT_TRUE(std::filesystem::exists(expected_path));
        const json expected = read_json(expected_path);

        std::vector<Problem> problems;
        const std::optional<json> request = parse_request(read_text(path), problems);
        if (request) {
            if (is_campaign(*request)) {
                const std::vector<json> members = expand_campaign(*request, problems);
                EXPECT_TRUE(members.empty());
            } else {
                problems = validate_experiment(*request);
            }
        }
        ASSERT_FALSE(problems.empty());
        const bool found = std::any_of(problems.begin(), problems.end(), [&](const Problem& p) {
            return p.code == expected.at("code") && p.pointer == expected.at("pointer");
        });
        EXPECT_TRUE(found) << "expected " << expected.dump() << ", got" << describe(problems);
        for (const Problem& p : problems) {
            EXPECT_NE(codes::find(p.code), nullptr) << p.code;
            EXPECT_FALSE(p.detail.empty());
            EXPECT_FALSE(p.allowed.empty()) << p.code << " " << p.pointer;
            // The detail names the field.
            if (!p.pointer.empty() && p.code != codes::campaign_member_invalid) {
                EXPECT_NE(p.detail.find(p.pointer), std::string::npos) << p.detail;
            }
        }
    }
}

}  // namespace
}  // namespace demlab::spec
