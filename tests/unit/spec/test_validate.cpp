// Validation messages: code, pointer, value, allowed range and a detail in plain words.

#include <gtest/gtest.h>

#include <algorithm>

#include "spec/codes.hpp"
#include "spec/validate.hpp"
#include "spec/valijson_check.hpp"

namespace demlab::spec {
namespace {

using nlohmann::json;

json minimal(const std::string& series = "I") { return {{"series", series}, {"seed", 3}}; }

json series_iv(int condition) {
    json r = minimal("IV");
    r["loading"] = {{"n", 2}, {"gamma_o", 0.01}, {"condition", condition}};
    return r;
}

bool has(const std::vector<Problem>& problems, std::string_view code, const std::string& pointer) {
    return std::any_of(problems.begin(), problems.end(),
                       [&](const Problem& p) { return p.code == code && p.pointer == pointer; });
}

TEST(Validate, MinimalRequestsOfEverySeriesAreValid) {
    EXPECT_TRUE(validate_experiment(minimal("I")).empty());
    EXPECT_TRUE(validate_experiment(minimal("II")).empty());
    json iii = minimal("III");
    iii["loading"]["n"] = 4;
    EXPECT_TRUE(validate_experiment(iii).empty());
    for (int c = 1; c <= 5; ++c) EXPECT_TRUE(validate_experiment(series_iv(c)).empty()) << c;
}

TEST(Validate, RangeErrorNamesFieldValueAndAllowedRange) {
    json r = minimal();
    r["assembly"]["generate"]["particles"] = 500000;
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    const Problem& p = problems[0];
    EXPECT_EQ(p.code, codes::above_maximum);
    EXPECT_EQ(p.pointer, "/assembly/generate/particles");
    EXPECT_EQ(p.value, 500000);
    EXPECT_EQ(p.allowed, "16..200000");
    EXPECT_EQ(p.status, 422);
    EXPECT_EQ(p.title, "Value above the maximum");
    EXPECT_EQ(
        p.detail,
        "/assembly/generate/particles: 500000 is above the maximum 200000 (allowed 16..200000)");
}

TEST(Validate, ExclusiveBoundsAreSpelledOut) {
    json r = minimal();
    r["numerics"]["time_step_fraction"] = 0.5;
    r["material"]["kt_over_kn"] = 0;
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 2u);
    // Members are visited in key order: material before numerics.
    EXPECT_EQ(problems[0].code, codes::below_minimum);
    EXPECT_EQ(problems[0].pointer, "/material/kt_over_kn");
    EXPECT_EQ(problems[0].allowed, "> 0 and <= 10");
    EXPECT_NE(problems[0].detail.find("not above the exclusive minimum 0"), std::string::npos);
    EXPECT_EQ(problems[1].code, codes::above_maximum);
    EXPECT_EQ(problems[1].allowed, "> 0 and <= 0.35");
    EXPECT_EQ(
        problems[1].detail,
        "/numerics/time_step_fraction: 0.5 is above the maximum 0.35 (allowed > 0 and <= 0.35)");
}

TEST(Validate, BoundaryValuesAreAccepted) {
    json r = minimal();
    r["numerics"]["time_step_fraction"] = 0.35;
    r["assembly"]["generate"] = {{"particles", 16}, {"d_min", 0.1}, {"d_max", 10}};
    r["seed"] = 9007199254740991ULL;
    EXPECT_TRUE(validate_experiment(r).empty());
    r["seed"] = 9007199254740992ULL;
    EXPECT_TRUE(has(validate_experiment(r), codes::above_maximum, "/seed"));
    r["seed"] = -1;
    EXPECT_TRUE(has(validate_experiment(r), codes::below_minimum, "/seed"));
}

TEST(Validate, TypeErrorSaysWhatWasExpected) {
    json r = minimal();
    r["seed"] = "three";
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::wrong_type);
    EXPECT_EQ(problems[0].allowed, "an integer 0..9007199254740991");
    EXPECT_EQ(problems[0].detail,
              "/seed: expected an integer 0..9007199254740991, got string \"three\"");
}

TEST(Validate, RequiredAndUnknownFields) {
    json r = {{"seed", 1}, {"colour", "red"}};
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 2u);
    EXPECT_TRUE(has(problems, codes::required_missing, "/series"));
    EXPECT_TRUE(has(problems, codes::unknown_field, "/colour"));
    for (const auto& p : problems) {
        if (p.code == codes::required_missing) {
            EXPECT_EQ(p.allowed, R"(one of "I", "II", "III", "IV")");
        } else {
            EXPECT_NE(p.allowed.find("series"), std::string::npos);
            EXPECT_NE(p.allowed.find("numerics"), std::string::npos);
        }
    }
}

TEST(Validate, OneOfChoices) {
    json r = minimal();
    r["loading"]["rate"] = json::object();
    r["material"]["stiffness"] = {{"kn_over_p0", 1e4}, {"indentation", 1e-3}};
    r["assembly"] = {{"stored", {{"id", std::string(64, 'a')}}}, {"generat", json::object()}};
    const std::vector<Problem> problems = validate_experiment(r);
    EXPECT_TRUE(has(problems, codes::choice_missing, "/loading/rate"));
    EXPECT_TRUE(has(problems, codes::choice_ambiguous, "/material/stiffness"));
    EXPECT_TRUE(has(problems, codes::unknown_field, "/assembly/generat"));
    EXPECT_EQ(problems.size(), 3u);
    for (const auto& p : problems) {
        if (p.code == codes::choice_ambiguous) {
            EXPECT_EQ(p.allowed, "exactly one of: kn_over_p0, indentation");
        }
    }
}

TEST(Validate, ErrorsInsideTheChosenBranchAreReportedThere) {
    json r = minimal();
    r["assembly"] = {{"import", {{"format", "pdb"}}}};
    const std::vector<Problem> problems = validate_experiment(r);
    EXPECT_TRUE(has(problems, codes::required_missing, "/assembly/import/content"));
    EXPECT_TRUE(has(problems, codes::value_not_allowed, "/assembly/import/format"));
    EXPECT_EQ(problems.size(), 2u);
}

TEST(Validate, SeriesRules) {
    json r = minimal("II");
    r["loading"] = {{"n", 4}, {"phi", 0.5}, {"gamma_o", 0.01}, {"increment", json::object()}};
    std::vector<Problem> problems = validate_experiment(r);
    EXPECT_EQ(problems.size(), 4u);
    for (const char* field :
         {"/loading/n", "/loading/phi", "/loading/gamma_o", "/loading/increment"}) {
        EXPECT_TRUE(has(problems, codes::field_not_for_series, field)) << field;
    }
    EXPECT_EQ(problems[0].detail.find("/loading/gamma_o: not used by Series II"), 0u)
        << problems[0].detail;

    problems = validate_experiment(minimal("IV"));
    EXPECT_TRUE(has(problems, codes::field_required_for_series, "/loading/n"));
    EXPECT_TRUE(has(problems, codes::field_required_for_series, "/loading/gamma_o"));
    EXPECT_TRUE(has(problems, codes::field_required_for_series, "/loading/condition"));
    EXPECT_EQ(problems.size(), 3u);
}

TEST(Validate, ConditionRules) {
    json r = series_iv(2);
    r["loading"]["increment"] = {{"sign", -1}, {"gradient_ratio", 0.5}};
    std::vector<Problem> problems = validate_experiment(r);
    EXPECT_TRUE(has(problems, codes::field_not_for_condition, "/loading/increment/sign"));
    EXPECT_TRUE(has(problems, codes::field_not_for_condition, "/loading/increment/gradient_ratio"));
    EXPECT_EQ(problems.size(), 2u);

    r = series_iv(5);
    r["loading"]["increment"] = {{"gradient_ratio", 0.5}};
    EXPECT_TRUE(validate_experiment(r).empty());
    r = series_iv(3);
    r["loading"]["increment"] = {{"sign", -1}};
    EXPECT_TRUE(validate_experiment(r).empty());
    r["loading"]["increment"]["sign"] = 0;
    EXPECT_TRUE(has(validate_experiment(r), codes::value_not_allowed, "/loading/increment/sign"));
}

TEST(Validate, DiameterOrderUsesDefaults) {
    json r = minimal();
    r["assembly"]["generate"]["d_max"] = 1.40;
    r["assembly"]["generate"]["d_min"] = 0.99;
    EXPECT_TRUE(validate_experiment(r).empty());
    r["assembly"]["generate"] = {{"d_min", 1.5}};  // d_max defaults to 1.40
    const std::vector<Problem> problems = validate_experiment(r);
    EXPECT_TRUE(has(problems, codes::diameter_order, "/assembly/generate/d_min"));
    EXPECT_TRUE(has(problems, codes::above_maximum, "/assembly/generate/d_min"));
}

// "paper_cell_height" is the paper's law for the paper's range of diameters only.
TEST(Validate, ThePaperCellHeightSizesNeedThePapersDiameters) {
    json r = minimal();
    r["assembly"]["generate"]["sizes"] = "paper_cell_height";
    EXPECT_TRUE(validate_experiment(r).empty());
    r["assembly"]["generate"]["d_max"] = 1.40;  // the default, given
    EXPECT_TRUE(validate_experiment(r).empty());
    r["assembly"]["generate"]["d_min"] = 0.5;
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::value_not_allowed);
    EXPECT_EQ(problems[0].pointer, "/assembly/generate/sizes");
    EXPECT_NE(problems[0].detail.find("d_min 0.5"), std::string::npos) << problems[0].detail;
    r["assembly"]["generate"]["sizes"] = "power_law";
    EXPECT_TRUE(validate_experiment(r).empty());
    r["assembly"]["generate"]["sizes"] = "uniform";
    EXPECT_TRUE(has(validate_experiment(r), codes::value_not_allowed, "/assembly/generate/sizes"));
}

TEST(Validate, SnapshotsMustLieWithinTheLoading) {
    json r = minimal("II");
    r["loading"]["gamma_max"] = 0.02;
    r["outputs"]["snapshots"] = {0.02, 0.03};
    std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::snapshot_beyond_loading);
    EXPECT_EQ(problems[0].pointer, "/outputs/snapshots/1");
    EXPECT_EQ(problems[0].allowed, "0..0.02 (gamma_max)");

    r = minimal("I");
    r["outputs"]["snapshots"] = {0.06};  // default gamma_max 0.05
    EXPECT_TRUE(
        has(validate_experiment(r), codes::snapshot_beyond_loading, "/outputs/snapshots/0"));

    r = series_iv(1);
    r["outputs"]["snapshots"] = {0.011};  // gamma_o 0.01 + default size 0.001
    EXPECT_TRUE(validate_experiment(r).empty());
    r["outputs"]["snapshots"] = {0.0111};
    EXPECT_TRUE(
        has(validate_experiment(r), codes::snapshot_beyond_loading, "/outputs/snapshots/0"));
}

TEST(Validate, VoidCellsNeedSnapshotsAndAnIncrementInRange) {
    json r = minimal("I");
    r["outputs"]["void_cells"] = true;
    std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::void_cells_without_snapshots);
    EXPECT_EQ(problems[0].pointer, "/outputs/void_cells");
    EXPECT_NE(problems[0].detail.find("outputs.snapshots"), std::string::npos);
    r["outputs"]["snapshots"] = {0.0};
    EXPECT_TRUE(validate_experiment(r).empty());
    r["outputs"]["void_cell_increment"] = 0.0;
    EXPECT_TRUE(has(validate_experiment(r), codes::below_minimum, "/outputs/void_cell_increment"));
    r["outputs"]["void_cell_increment"] = 0.02;
    problems = validate_experiment(r);
    ASSERT_TRUE(has(problems, codes::above_maximum, "/outputs/void_cell_increment"));
    EXPECT_NE(problems[0].allowed.find("0.01"), std::string::npos) << problems[0].allowed;
}

TEST(Validate, AccuracyAllowsOmittingRateAndTimeStep) {
    json r = minimal();
    r["accuracy"] = {{"sigma21_abs", 0.1}};
    EXPECT_TRUE(validate_experiment(r).empty());
    r["accuracy"] = json::object();
    EXPECT_TRUE(has(validate_experiment(r), codes::required_missing, "/accuracy/sigma21_abs"));
}

TEST(Validate, AccuracyRefusesTheFieldsItChooses) {
    json r = minimal("II");
    r["accuracy"] = {{"sigma21_abs", 0.1}};
    r["loading"]["rate"] = {{"inertial_number", 1e-3}};
    r["numerics"]["time_step_fraction"] = 0.2;
    r["numerics"]["local_damping"] = 0.3;
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 3u);
    EXPECT_TRUE(has(problems, codes::field_not_with_accuracy, "/numerics/local_damping"));
    EXPECT_TRUE(has(problems, codes::field_not_with_accuracy, "/loading/rate"));
    EXPECT_TRUE(has(problems, codes::field_not_with_accuracy, "/numerics/time_step_fraction"));
    EXPECT_NE(problems[0].detail.find("omit"), std::string::npos) << problems[0].detail;
    r.erase("accuracy");
    EXPECT_TRUE(validate_experiment(r).empty());

    json iii = minimal("III");
    iii["loading"] = {{"n", 2}};
    iii["accuracy"] = {{"sigma21_abs", 0.1}};
    EXPECT_TRUE(has(validate_experiment(iii), codes::field_not_for_series, "/accuracy"));
}

TEST(Validate, ServoGainBeyondTheDeadbeatCorrectionAtItsStepIsRefused) {
    json r = minimal("II");
    r["numerics"]["servo_gain"] = 0.5;  // at the default fraction 0.3: a per-step gain of 1.5
    std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::above_maximum);
    EXPECT_EQ(problems[0].pointer, "/numerics/servo_gain");
    EXPECT_NE(problems[0].detail.find("allowed <= 0.1 / time_step_fraction = 0.3333"),
              std::string::npos)
        << problems[0].detail;
    r["numerics"]["time_step_fraction"] = 0.1;  // the same gain at the finer step: 0.5 per step
    EXPECT_TRUE(validate_experiment(r).empty());
    r["numerics"]["servo_gain"] = 2.0;  // out of the schema's own range: one problem, not two
    problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].pointer, "/numerics/servo_gain");
    // A gain the run cannot use: 5e-324 passed and then failed the job three times as
    // system.002 (its per-step gain underflowed to 0).
    r["numerics"]["servo_gain"] = 5e-324;
    problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].pointer, "/numerics/servo_gain");
}

TEST(Validate, LongStringsAreCutInMessagesAtCodePointBoundaries) {
    json r = minimal();
    std::string label;
    for (int i = 0; i < 300; ++i) label += "\xc3\xa9";  // U+00E9, two bytes
    r["label"] = label;
    const std::vector<Problem> problems = validate_experiment(r);
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::string_length);
    EXPECT_NE(problems[0].detail.find("300 characters"), std::string::npos);
    EXPECT_LT(problems[0].value.get<std::string>().size(), 210u);
    EXPECT_NO_THROW((void)json(problems[0]).dump());  // valid UTF-8 throughout
}

TEST(Validate, NonObjectRequest) {
    const std::vector<Problem> problems = validate_experiment(json::array({1, 2}));
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::wrong_type);
    EXPECT_EQ(problems[0].pointer, "");
    EXPECT_EQ(problems[0].detail, "request: expected an object, got array [1,2]");
}

TEST(Validate, WrongTypesAtTheTopAreProblemsNotExceptions) {
    // A request the service once answered with 500: series of the wrong type, unknown member.
    std::vector<Problem> problems;
    ASSERT_NO_THROW(problems = validate_experiment(json{{"series", 42}, {"n", -1}}));
    EXPECT_TRUE(has(problems, codes::wrong_type, "/series")) << problems.size();
    EXPECT_FALSE(problems.empty());
    for (const json& bad :
         {json{{"series", nullptr}}, json{{"series", "II"}, {"loading", 5}},
          json{{"series", "IV"}, {"loading", {{"condition", "x"}}}},
          json{{"series", "I"}, {"outputs", {{"snapshots", "all"}}}},
          json{{"series", "I"}, {"assembly", {{"generate", {{"d_min", "a"}}}}}}}) {
        EXPECT_NO_THROW(problems = validate_experiment(bad)) << bad.dump();
        EXPECT_FALSE(problems.empty()) << bad.dump();
    }
}

TEST(Validate, ParseRequestReportsMalformedJson) {
    std::vector<Problem> problems;
    EXPECT_TRUE(parse_request(R"({"series": "I"})", problems).has_value());
    EXPECT_TRUE(problems.empty());
    EXPECT_FALSE(parse_request(R"({"series": )", problems).has_value());
    ASSERT_EQ(problems.size(), 1u);
    EXPECT_EQ(problems[0].code, codes::malformed_json);
    EXPECT_EQ(problems[0].status, 400);
    EXPECT_NE(problems[0].detail.find("byte"), std::string::npos);
}

// The explaining walker and the reference validator agree on what is a schema violation.
TEST(Validate, ValijsonAgreesWithTheWalker) {
    json good = series_iv(4);
    EXPECT_FALSE(detail::valijson_first_error("experiment", good).has_value());
    json bad = minimal();
    bad["outputs"]["slices"] = 0;
    const auto error = detail::valijson_first_error("experiment", bad);
    ASSERT_TRUE(error.has_value());
    EXPECT_EQ(error->first, "/outputs/slices");
    bad = minimal();
    bad["assembly"] = {{"stored", {{"id", "ABC"}}}};
    EXPECT_TRUE(detail::valijson_first_error("experiment", bad).has_value());
    EXPECT_TRUE(has(validate_experiment(bad), codes::string_format, "/assembly/stored/id"));
    json iii = minimal("III");
    iii["loading"]["n"] = 8;
    EXPECT_FALSE(detail::valijson_first_error("experiment", iii).has_value());
    iii["loading"]["n"] = 8.0;  // not an integer for either
    EXPECT_TRUE(detail::valijson_first_error("experiment", iii).has_value());
    EXPECT_TRUE(has(validate_experiment(iii), codes::wrong_type, "/loading/n"));
}

TEST(Problem, ToJsonHasRfc9457Members) {
    json r = minimal();
    r["material"]["friction"] = -1;
    const json j = validate_experiment(r).at(0);
    EXPECT_EQ(j.at("type"), "urn:demlab:problem:demlab.validation.103");
    EXPECT_EQ(j.at("title"), "Value below the minimum");
    EXPECT_EQ(j.at("status"), 422);
    EXPECT_EQ(j.at("code"), "demlab.validation.103");
    EXPECT_EQ(j.at("pointer"), "/material/friction");
    EXPECT_EQ(j.at("value"), -1);
    EXPECT_EQ(j.at("allowed"), "0..10");
    EXPECT_TRUE(j.at("detail").get<std::string>().starts_with("/material/friction: -1 is below"));
    EXPECT_FALSE(j.contains("errors"));
}

TEST(Problem, SeveralProblemsGoUnderErrors) {
    const json body = problems_to_json(validate_experiment(json{{"a", 1}, {"b", 2}}));
    EXPECT_EQ(body.at("errors").size(), 4u);  // series, seed missing; a, b unknown
    EXPECT_EQ(body.at("code"), body.at("errors").at(0).at("code"));
}

}  // namespace
}  // namespace demlab::spec
