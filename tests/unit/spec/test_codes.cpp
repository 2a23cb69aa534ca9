// The C++ code catalogue and proto/problems.md agree; codes are well formed and unique.

#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>
#include <vector>

#include "examples.hpp"
#include "spec/codes.hpp"
#include "spec/problem.hpp"

namespace demlab::spec {
namespace {

struct Row {
    int status;
    std::string title;
};

std::string trim(const std::string& s) {
    const auto first = s.find_first_not_of(' ');
    const auto last = s.find_last_not_of(' ');
    return first == std::string::npos ? "" : s.substr(first, last - first + 1);
}

/// Table rows "| `code` | status | title | when |" of proto/problems.md. (No <regex>: it trips
/// GCC 12 warnings under the sanitizers.)
std::map<std::string, Row> problems_md_rows() {
    std::istringstream text(
        test::read_text(std::filesystem::path(DEMLAB_SOURCE_DIR) / "proto" / "problems.md"));
    std::map<std::string, Row> rows;
    std::string line;
    while (std::getline(text, line)) {
        if (!line.starts_with("| `demlab.")) continue;
        std::vector<std::string> cells;
        std::istringstream parts(line.substr(1));
        std::string cell;
        while (std::getline(parts, cell, '|')) cells.push_back(trim(cell));
        EXPECT_EQ(cells.size(), 4u) << line;
        if (cells.size() < 4) continue;
        const std::string code = cells[0].substr(1, cells[0].size() - 2);  // strip backticks
        EXPECT_FALSE(cells[3].empty()) << code << ": 'when' is empty";
        EXPECT_TRUE(rows.emplace(code, Row{std::stoi(cells[1]), cells[2]}).second)
            << "duplicate " << code;
    }
    return rows;
}

bool well_formed(std::string_view code) {
    // demlab.<group>.<three digits>
    static const std::set<std::string_view> groups = {"request", "validation", "auth",  "resource",
                                                      "limits",  "numerics",   "system"};
    if (!code.starts_with("demlab.") || code.size() < 12) return false;
    const std::string_view rest = code.substr(7);
    const auto dot = rest.find('.');
    if (dot == std::string_view::npos || !groups.contains(rest.substr(0, dot))) return false;
    const std::string_view digits = rest.substr(dot + 1);
    return digits.size() == 3 &&
           std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; });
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
    std::set<std::string_view> seen;
    for (const codes::CodeInfo& info : codes::catalogue()) {
        EXPECT_TRUE(well_formed(info.code)) << info.code;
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
