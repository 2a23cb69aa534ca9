// Accuracy-targeted runs: the runner picks the cheapest calibrated setting within the tolerance,
// refuses a tolerance tighter than any it measured, and a run so chosen is the run with those
// numerics, with the choice recorded in its summary and payload.
#include "run/accuracy.hpp"

#include <gtest/gtest.h>

#include <string>

#include "spec/codes.hpp"
#include "spec/schemas.hpp"
#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {
double steps_per_strain(const run::CalibratedSetting& s) {
    return 1.0 / (s.inertial_number * s.time_step_fraction);
}
}  // namespace

TEST(Accuracy, ChoosesTheCheapestCalibratedSettingWithinTheTolerance) {
    for (spec::Series series : {spec::Series::I, spec::Series::II, spec::Series::IV}) {
        ASSERT_NE(run::calibration_for(series), nullptr);
        const run::Calibration& cal = *run::calibration_for(series);
        ASSERT_FALSE(cal.settings.empty());
        for (const run::CalibratedSetting& target : cal.settings) {
            for (double tol : {target.sigma21_error, target.sigma21_error * 1.01, 1.0}) {
                const run::AccuracyChoice c = run::choose_for_accuracy(tol, series);
                EXPECT_LE(c.setting.sigma21_error, tol);
                for (const run::CalibratedSetting& other : cal.settings) {
                    if (other.sigma21_error <= tol) {
                        EXPECT_LE(steps_per_strain(c.setting), steps_per_strain(other) * (1 + 1e-9))
                            << "a cheaper calibrated setting meets " << tol;
                    }
                }
            }
        }
    }
}

TEST(Accuracy, TighterThanAnyCalibratedSettingIsRefusedNamingTheField) {
    const run::Calibration& cal = *run::calibration_for(spec::Series::II);
    double tightest = 1.0;
    for (const auto& s : cal.settings) tightest = std::min(tightest, s.sigma21_error);
    try {
        run::choose_for_accuracy(0.5 * tightest, spec::Series::II);
        FAIL() << "an unreachable tolerance was accepted";
    } catch (const run::RunError& e) {
        EXPECT_EQ(e.code(), spec::codes::below_minimum);
        EXPECT_EQ(e.kind(), run::ErrorKind::user);
        const std::string what = e.what();
        EXPECT_NE(what.find("/accuracy/sigma21_abs"), std::string::npos) << what;
        EXPECT_NE(what.find("allowed >="), std::string::npos) << what;
    }
}

// Validation refuses what the runner could not promise before a job is queued: the schema's
// minimum is the calibration's tightest expected error (rounded up in the 3rd digit), so a
// recalibration that forgets the schema fails here.
TEST(Accuracy, TheSchemasMinimumIsTheCalibrationsTightestError) {
    const run::Calibration& cal = *run::calibration_for(spec::Series::II);
    double tightest = 1.0;
    for (const auto& s : cal.settings) tightest = std::min(tightest, s.sigma21_error);
    const double minimum =
        spec::schema_json("experiment")
            .at(nlohmann::json::json_pointer("/properties/accuracy/properties/sigma21_abs/minimum"))
            .get<double>();
    EXPECT_GE(minimum, tightest);
    EXPECT_LT(minimum, tightest * 1.002) << "the schema refuses tolerances the runner meets";
}

TEST(Accuracy, SeriesIIIIsNotCalibratedAndSaysSo) {
    EXPECT_EQ(run::calibration_for(spec::Series::III), nullptr);
    try {
        run::choose_for_accuracy(0.5, spec::Series::III);
        FAIL() << "Series III has no calibration";
    } catch (const run::RunError& e) {
        EXPECT_EQ(e.code(), spec::codes::field_not_for_series);
        EXPECT_NE(std::string(e.what()).find("/accuracy"), std::string::npos);
    }
}

TEST(Accuracy, ARunWithAToleranceIsTheRunWithTheChosenNumericsAndSaysSo) {
    nlohmann::json targeted = test::example("series_II");
    targeted["accuracy"] = {{"sigma21_abs", 0.2}};
    const run::AccuracyChoice choice = run::choose_for_accuracy(0.2, spec::Series::II);
    nlohmann::json explicit_ = test::example("series_II");
    explicit_["loading"]["rate"] = {{"inertial_number", choice.setting.inertial_number}};
    explicit_["numerics"]["time_step_fraction"] = choice.setting.time_step_fraction;
    explicit_["numerics"]["local_damping"] = choice.setting.local_damping;

    test::QuietControl c;
    const auto pa = test::scratch("accuracy_targeted");
    const auto pb = test::scratch("accuracy_explicit");
    const auto ra = test::run_spec(test::canonical(targeted), pa, c);
    const auto rb = test::run_spec(test::canonical(explicit_), pb, c);

    ASSERT_TRUE(ra.summary.contains("accuracy"));
    const auto& acc = ra.summary["accuracy"];
    EXPECT_EQ(acc["requested_sigma21_abs"].get<double>(), 0.2);
    EXPECT_EQ(acc["inertial_number"].get<double>(), choice.setting.inertial_number);
    EXPECT_EQ(acc["time_step_fraction"].get<double>(), choice.setting.time_step_fraction);
    EXPECT_EQ(acc["local_damping"].get<double>(), choice.setting.local_damping);
    EXPECT_LE(acc["expected_sigma21_error"].get<double>(), 0.2);
    EXPECT_FALSE(rb.summary.contains("accuracy"));
    EXPECT_EQ(ra.summary["steps"], rb.summary["steps"]);
    EXPECT_EQ(ra.summary["dt"].get<double>(), rb.summary["dt"].get<double>());

    auto a = store::PayloadReader::open(pa);
    auto b = store::PayloadReader::open(pb);
    EXPECT_EQ(a.read("/timeseries/sigma21").data, b.read("/timeseries/sigma21").data);
    const auto stored = nlohmann::json::parse(a.root_attributes()["summary"].get<std::string>());
    EXPECT_EQ(stored["accuracy"], acc) << "the payload carries the choice too";
}
