// What a running job reports: the cell's γ and σ21 at the reported step (a client draws the live
// stress-strain curve from them), and an ETA from the stepping alone.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <map>
#include <vector>

#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {
using Clock = std::chrono::steady_clock;

class RecordingControl : public run::Control {
  public:
    void on_progress(const run::Progress& p) override {
        reports.push_back(p);
        at.push_back(Clock::now());
    }
    bool cancel_requested() const override { return false; }
    std::vector<run::Progress> reports;
    std::vector<Clock::time_point> at;  ///< when each report arrived
};

double seconds(Clock::time_point a, Clock::time_point b) {
    return std::chrono::duration<double>(b - a).count();
}
}  // namespace

// Every report of the shear carries γ and σ21, and they are the payload's own values at that
// step: the time series records every step here (its interval is below one step's strain), so
// each report's step has a row to compare with, bit for bit.
TEST(Progress, ShearReportsCarryTheCellsStrainAndStressAtTheirStep) {
    nlohmann::json spec = test::example("series_II");
    spec["outputs"]["timeseries_interval"] = 1e-7;
    spec["outputs"]["snapshots"] = nlohmann::json::array();
    spec["loading"]["gamma_max"] = 0.001;
    RecordingControl c;
    const auto path = test::scratch("progress_series_II");
    test::run_spec(test::canonical(spec), path, c);

    const auto r = store::PayloadReader::open(path);
    const auto steps = r.read("/timeseries/step").data;
    const auto gammas = r.read("/timeseries/gamma").data;
    const auto sigmas = r.read("/timeseries/sigma21").data;
    ASSERT_FALSE(steps.empty());
    std::map<std::int64_t, std::size_t> row_of;
    for (std::size_t k = 0; k < steps.size(); ++k)
        row_of[static_cast<std::int64_t>(steps[k] - steps[0])] = k;

    int shear_reports = 0, compared = 0;
    for (const run::Progress& p : c.reports) {
        if (p.stage.rfind("assembly", 0) == 0) {
            EXPECT_FALSE(p.gamma) << p.stage;
            EXPECT_FALSE(p.sigma21) << p.stage;
            continue;
        }
        ++shear_reports;
        ASSERT_TRUE(p.gamma && p.sigma21) << "step " << p.step;
        const auto row = row_of.find(p.step);
        if (row == row_of.end()) continue;
        ++compared;
        EXPECT_EQ(*p.gamma, gammas[row->second]) << "step " << p.step;
        EXPECT_EQ(*p.sigma21, sigmas[row->second]) << "step " << p.step;
    }
    EXPECT_GT(shear_reports, 3);
    EXPECT_GT(compared, shear_reports / 2) << "the time series missed most reported steps";
    std::filesystem::remove(path);
}

// The ETA extrapolates the stepping's own rate: the part done since the loop began, over the time
// it took. A resumed run starts part-way; a packing made first took time the shear does not.
TEST(Progress, EtaExtrapolatesTheStepsDoneSinceTheLoopBegan) {
    EXPECT_DOUBLE_EQ(run::estimate_eta_s(10.0, 0.25, 0.0), 30.0);
    EXPECT_DOUBLE_EQ(run::estimate_eta_s(10.0, 0.75, 0.5), 10.0);
    EXPECT_DOUBLE_EQ(run::estimate_eta_s(10.0, 1.0, 0.0), 0.0);
    // Nothing done yet, or no time: unknown, reported as 0.
    EXPECT_EQ(run::estimate_eta_s(10.0, 0.5, 0.5), 0.0);
    EXPECT_EQ(run::estimate_eta_s(0.0, 0.5, 0.0), 0.0);
    // A servo-driven stage's estimate may overshoot its plan: never a negative ETA.
    EXPECT_EQ(run::estimate_eta_s(10.0, 1.2, 0.0), 0.0);
}

// The packing is made first (an empty cache forces it), and its time is not the shear's: the time
// each ETA extrapolates, eta·f/(1 − f), fits between the last report of the packing and the report
// itself. Measured from the call's start it held the packing's time too, and the first ETAs of a
// job that made its packing were several times the run's remaining time.
TEST(Progress, TheEtaLeavesOutTheTimeSpentMakingThePacking) {
    nlohmann::json spec = test::example("series_I");
    spec["assembly"]["generate"]["particles"] = 100;
    spec["outputs"]["snapshots"] = nlohmann::json::array();
    spec["loading"]["gamma_max"] = 0.002;
    const auto cache =
        std::filesystem::path(DEMLAB_TEST_CACHE) / ("empty-cache-" + std::to_string(::getpid()));
    std::filesystem::remove_all(cache);
    RecordingControl c;
    run::Options o;
    o.payload = test::scratch("progress_eta");
    o.assembly_cache = cache;
    run::execute(test::canonical(spec), o, c);

    std::size_t last_assembly = 0;
    for (std::size_t k = 0; k < c.reports.size(); ++k)
        if (c.reports[k].stage.rfind("assembly", 0) == 0) last_assembly = k;
    ASSERT_TRUE(c.reports.front().stage.rfind("assembly", 0) == 0);
    // The test means something only if making the packing took measurable time.
    ASSERT_GT(seconds(c.at.front(), c.at[last_assembly]), 0.01);
    int checked = 0;
    for (std::size_t k = last_assembly + 1; k < c.reports.size(); ++k) {
        const run::Progress& p = c.reports[k];
        if (!(p.eta_s > 0.0) || p.fraction >= 1.0) continue;
        const double extrapolated = p.eta_s * p.fraction / (1.0 - p.fraction);
        EXPECT_LE(extrapolated, seconds(c.at[last_assembly], c.at[k]) + 1e-6)
            << "report " << k << " at fraction " << p.fraction;
        ++checked;
    }
    EXPECT_GT(checked, 3);
    std::filesystem::remove_all(cache);
    std::filesystem::remove(o.payload);
}
