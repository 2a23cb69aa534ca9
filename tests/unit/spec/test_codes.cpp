// The C++ code catalogue and proto/problems.md agree; codes are well formed and unique.

#include <gtest/gtest.h>

#include <map>
#include <regex>
#include <set>
#include <sstream>

#include "examples.hpp"
#include "spec/codes.hpp"
#include "spec/problem.hpp"

namespace demlab::spec {
namespace {

struct Row {
    int status;
    std::string title;
};

/// Table rows "| `code` | status | title | when |" of proto/problems.md.
std::map<std::string, Row> problems_md_rows() {
    std::istringstream text(
        test::read_text(std::filesystem::path(DEMLAB_SOURCE_DIR) / "proto" / "problems.md"));
    const std::regex row(R"(^\| `(demlab\.[a-z]+\.[0-9]{3})` \| ([0-9]{3}) \| ([^|]+?) \| .+ \|$)");
    std::map<std::string, Row> rows;
    std::string line;
    while (std::getline(text, line)) {
        std::smatch m;
        if (std::regex_match(line, m, row)) {
            EXPECT_TRUE(rows.emplace(m[1], Row{std::stoi(m[2]), m[3]}).second)
                << "duplicate " << m[1];
        }
    }
    return rows;
}

TEST(Codes, CatalogueMatchesProblemsMd) {
    const auto rows = problems_md_rows();
    ASSERT_GE(rows.size(), 40u);
    EXPECT_EQ(rows.size(), codes::catalogue().size());
    for (const codes::CodeInfo& info : codes::catalogue()) {
        const auto it = rows.find(std::string(info.code));
        ASSERT_NE(it, rows.end()) << info.code << " is not in proto/problems.md";
        EXPECT_EQ(it->second.status, info.status) << info.code;
        EXPECT_EQ(it->second.title, info.title) << info.code;
    }
}

TEST(Codes, AreWellFormedAndUnique) {
    const std::regex form(
        R"(demlab\.(request|validation|auth|resource|limits|numerics|system)\.[0-9]{3})");
    std::set<std::string_view> seen;
    for (const codes::CodeInfo& info : codes::catalogue()) {
        EXPECT_TRUE(std::regex_match(std::string(info.code), form)) << info.code;
        EXPECT_TRUE(seen.insert(info.code).second) << info.code;
        EXPECT_GE(info.status, 400);
        EXPECT_FALSE(info.title.empty());
    }
    EXPECT_EQ(codes::find("demlab.validation.999"), nullptr);
}

TEST(Codes, MakeProblemTakesTitleAndStatusFromTheCatalogue) {
    const Problem p = make_problem(codes::queue_full, "", "queue full");
    EXPECT_EQ(p.status, 503);
    EXPECT_EQ(p.title, "Queue full");
    const Problem q = make_problem(codes::not_found, "/id", "no job 7");
    EXPECT_EQ(q.status, 404);
}

}  // namespace
}  // namespace demlab::spec
