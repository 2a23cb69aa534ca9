// Hard cases that must be refused before anything runs, with the offending field named: the
// validator's pointer and allowed range for values outside the schema, the runner's RunError for
// what only the packing can tell.
#include <gtest/gtest.h>

#include <chrono>
#include <string>
#include <vector>

#include "dem/simulation.hpp"
#include "run/runner.hpp"
#include "spec/codes.hpp"
#include "spec/validate.hpp"
#include "tiny_packing.hpp"

using namespace demlab;
using json = nlohmann::json;

namespace {
// The first problem of a request that must be refused; fails the test when there is none.
spec::Problem only_problem(const json& request) {
    const auto problems = spec::validate_experiment(request);
    EXPECT_EQ(problems.size(), 1u) << request.dump();
    return problems.empty() ? spec::Problem{} : problems.front();
}

json series_iv() { return test::example("series_IV_condition1_unloading"); }
}  // namespace

TEST(StabilityRefusal, TimeStepFractionAboveTheSchemaLimitIsRefusedAndTheLimitIsStable) {
    json r = test::base_spec("I");
    r["numerics"]["time_step_fraction"] = 0.36;
    const auto p = only_problem(r);
    EXPECT_EQ(p.code, spec::codes::above_maximum);
    EXPECT_EQ(p.pointer, "/numerics/time_step_fraction");
    EXPECT_NE(p.allowed.find("0.35"), std::string::npos) << p.allowed;
    r["numerics"]["time_step_fraction"] = 0.0;
    EXPECT_EQ(only_problem(r).code, spec::codes::below_minimum);
    // The schema's limit must itself lie below the integrator's: dt = f sqrt(m_min / max(kn, kt))
    // against 2 / sqrt(max(2 kn, 6 kt) / m_min), worst at the stiffest tangential spring allowed.
    for (double kt_over_kn : {0.01, 1.0, 10.0}) {
        const dem::ContactLaw law{1.0, kt_over_kn, 0.5, 0.0, false};
        const double m_min = 1.0;
        const double dt = 0.35 * std::sqrt(m_min / std::max(law.kn, law.kt));
        EXPECT_LT(dt, 0.5 * law.critical_time_step(m_min)) << kt_over_kn;
    }
}

TEST(StabilityRefusal, TargetStressAtOrAboveZeroIsRefused) {
    for (double s : {0.0, 0.5}) {
        json r = test::base_spec("I");
        r["loading"]["sigma22"] = s;
        const auto p = only_problem(r);
        EXPECT_EQ(p.code, spec::codes::above_maximum) << s;
        EXPECT_EQ(p.pointer, "/loading/sigma22");
    }
}

TEST(StabilityRefusal, ZeroSeriesIvIncrementIsRefused) {
    json r = series_iv();
    r["loading"]["increment"]["size"] = 0.0;
    const auto p = only_problem(r);
    EXPECT_EQ(p.code, spec::codes::below_minimum);
    EXPECT_EQ(p.pointer, "/loading/increment/size");
    EXPECT_FALSE(p.allowed.empty());
}

TEST(StabilityRefusal, ZeroStrainAndSizeRatiosBeyondTheSchemaAreRefused) {
    json r = test::base_spec("I");
    r["loading"]["gamma_max"] = 0.0;
    EXPECT_EQ(only_problem(r).pointer, "/loading/gamma_max");
    r = test::base_spec("I");
    r["assembly"]["generate"]["d_min"] = 0.05;
    EXPECT_EQ(only_problem(r).pointer, "/assembly/generate/d_min");
    r = test::base_spec("I");
    r["assembly"]["generate"]["d_max"] = 12.0;
    EXPECT_EQ(only_problem(r).pointer, "/assembly/generate/d_max");
    r = test::base_spec("I");
    r["material"]["stiffness"] = {{"kn_over_p0", 2e7}};
    EXPECT_EQ(only_problem(r).pointer, "/material/stiffness/kn_over_p0");
}

TEST(StabilityRefusal, CellTooNarrowForTheShearIsRefusedBeforeRunning) {
    // 24 disks, 3 across: wide enough at gamma = 0, but the sheared seam's offset brings periodic
    // images within the pair cut-off (l1 < 2 c (1 + |offset| / l2)) before gamma = 0.3.
    auto s = test::tiny_spec("I", 3, 8);
    s["loading"]["gamma_max"] = 0.3;
    s["loading"]["rate"] = {{"strain_rate", 0.01}};
    s["outputs"] = {{"timeseries_interval", 0.01}, {"profile_interval", 0.1}, {"slices", 4}};
    test::QuietControl c;
    try {
        test::run_spec(test::canonical(s), test::scratch("stability_narrow"), c);
        FAIL() << "a cell narrower than its periodic images need ran";
    } catch (const run::RunError& e) {
        EXPECT_EQ(e.code(), spec::codes::cell_too_small);
        EXPECT_EQ(e.kind(), run::ErrorKind::user);
        EXPECT_NE(std::string(e.what()).find("/assembly"), std::string::npos) << e.what();
        // Reports of making (or waiting for) the packing are not the run: none of its own.
        EXPECT_EQ(c.experiment_reports, 0) << "refused after it started shearing: " << e.what();
    }
}

TEST(StabilityRefusal, WidestSizeRatioWithFewDisksIsRefusedBeforeGenerating) {
    // d_max / d_min = 100, the schema's widest: 400 disks give a cell of ~7 D50 across, narrower
    // than twice the cut-off of the largest disk (~2.9 D50) once sheared.
    auto s = test::base_spec("I");
    s["assembly"]["generate"]["d_min"] = 0.1;
    s["assembly"]["generate"]["d_max"] = 10.0;
    ASSERT_TRUE(spec::validate_experiment(s).empty());
    test::QuietControl c;
    const auto t0 = std::chrono::steady_clock::now();
    try {
        test::run_spec(test::canonical(s), test::scratch("stability_widest"), c);
        FAIL() << "a packing too small for its largest disk ran";
    } catch (const run::RunError& e) {
        EXPECT_EQ(e.code(), spec::codes::cell_too_small);
        EXPECT_EQ(e.kind(), run::ErrorKind::user);
        EXPECT_EQ(std::string(e.what()).rfind("/assembly/generate/particles", 0), 0u) << e.what();
    }
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0)
        << "refused only after generating";
}

namespace {
class NoticeControl : public test::QuietControl {
  public:
    void on_notice(const std::string& message) override { notices.push_back(message); }
    std::vector<std::string> notices;
};
}  // namespace

TEST(StabilityRefusal, WaveShorterThanTwoControllerNodesIsReported) {
    // l2 ~ 9 D50 carries ~9 nodes at the default spacing: 8 periods alias to another mode. The
    // service's own small tests run such specs, so the runner says so rather than refusing.
    auto s = test::tiny_spec("III");
    s["loading"]["n"] = 8;
    s["loading"]["gamma_max"] = 1e-4;
    s["outputs"] = {{"timeseries_interval", 1e-5}, {"profile_interval", 1e-4}, {"slices", 16}};
    NoticeControl c;
    test::run_spec(test::canonical(s), test::scratch("stability_aliased"), c);
    ASSERT_EQ(c.notices.size(), 1u);
    EXPECT_EQ(c.notices[0].rfind("/loading/n", 0), 0u) << c.notices[0];
    // Resolved: 4 periods on the same cell at half the node spacing.
    s["loading"]["n"] = 4;
    s["numerics"] = {{"body_force", {{"node_spacing", 0.5}}}};
    NoticeControl ok;
    test::run_spec(test::canonical(s), test::scratch("stability_resolved"), ok);
    EXPECT_TRUE(ok.notices.empty());
}
