// Series IV: each Table 1 condition advances one measure and leaves the other two stationary, as
// measured from the particle field (not from the imposed dA, dB): the increment of the slices' mean
// displacement is projected on the mode, so a controller that lags, shifts the phase or misses the
// amplitude shows up as a change of the measures that should stay put. Branches share one stored
// uniform stage, and a branch equals a run from scratch.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <vector>

#include "measure/bin_average.hpp"
#include "protocol/loading.hpp"
#include "run/recorder.hpp"
#include "run/series_iv_prefix.hpp"
#include "spec/canonical.hpp"
#include "spec/experiment_spec.hpp"
#include "store/fault_injection.hpp"
#include "store/payload_reader.hpp"
#include "store/payload_writer.hpp"
#include "support/forked_child.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {
constexpr int kWave = 2;
constexpr double kSize =
    1e-3;  // the moved measure's increment (dgamma, |dgamma'| D50, dgamma'' D50^2)

nlohmann::json increment_spec(int condition, int sign, int seed = 1, int wave = kWave) {
    auto spec = test::example("series_IV_condition2");
    spec["seed"] = seed;
    spec["loading"]["n"] = wave;
    spec["loading"]["phi"] = 0.3;
    spec["loading"]["gamma_o"] = 0.002;
    spec["loading"]["condition"] = condition;
    spec["loading"]["increment"] = {{"size", kSize}};
    if (condition == 1 || condition == 3) spec["loading"]["increment"]["sign"] = sign;
    return test::canonical(spec);
}

// The increments of gamma, gamma' D50 and gamma'' D50^2 at the condition's reading levels, from the
// payload's baseline (end of the uniform stage) and final profile rows.
struct Measured {
    double dgamma = 0.0, dgamma_p = 0.0, dgamma_pp = 0.0;
};

Measured measured_increments(const std::filesystem::path& payload, int condition,
                             int wave = kWave) {
    auto r = store::PayloadReader::open(payload);
    const auto stage = r.read("/profiles/stage").data;
    const auto gamma = r.read("/profiles/gamma").data;
    const auto u = r.read("/profiles/u1_fluct");
    const auto x2 = r.read("/profiles/x2");
    const auto rows = static_cast<std::size_t>(u.dims[0]),
               slices = static_cast<std::size_t>(u.dims[1]);
    std::size_t base = 0;
    for (std::size_t k = 0; k < rows; ++k)
        if (stage[k] == 0.0) base = k;  // the last row of the uniform stage is its end
    const std::size_t last = rows - 1;
    EXPECT_LT(base, last);
    const double h = x2.data[last * slices + 1] - x2.data[last * slices];
    const double k = 2.0 * M_PI * wave / (h * static_cast<double>(slices));
    // Projection of the change of the slice means on cos and sin of the mode, corrected for the
    // slice averaging; the packing's mean displacement is not part of the profile.
    double mean = 0.0;
    for (std::size_t j = 0; j < slices; ++j)
        mean += u.data[last * slices + j] - u.data[base * slices + j];
    mean /= static_cast<double>(slices);
    double c = 0.0, s = 0.0;
    for (std::size_t j = 0; j < slices; ++j) {
        const double du = u.data[last * slices + j] - u.data[base * slices + j] - mean;
        const double th = k * x2.data[last * slices + j] - 0.3;
        c += du * std::cos(th);
        s += du * std::sin(th);
    }
    const double norm = 2.0 / static_cast<double>(slices) /
                        measure::box_average_factor(wave, static_cast<int>(slices));
    c *= norm;
    s *= norm;
    const double dA = gamma[last] - gamma[base];
    // du = c cos(theta) + s sin(theta): gamma = dA - c k sin + s k cos, gamma' = -k^2 (c cos + s
    // sin), gamma'' = k^3 (c sin - s cos).
    Measured m;
    if (condition == 3) {  // read where sin(theta) = 1
        m = {dA - c * k, -s * k * k, c * k * k * k};
    } else if (condition == 1) {  // read everywhere: the largest gradient measures over theta
        const double amp = std::hypot(c, s);
        m = {dA, amp * k * k, amp * k * k * k};
    } else {  // read where sin(theta) = 0 (cos = +1 and -1: the worse of the two)
        m = {std::abs(dA) + std::abs(s) * k, std::abs(c) * k * k, std::abs(s) * k * k * k};
    }
    return m;
}

struct Case {
    int condition, sign;
    /// Packings to run. The moved measure is checked on each, the stationary ones on their mean:
    /// one 400-disk packing's slice-mean fluctuation moves a stationary measure by a few per cent
    /// of a small increment.
    std::vector<int> seeds{1};
    int wave = kWave;
};

void expect_only_the_requested_measure_moves(const Case& cc) {
    test::QuietControl control;
    const std::size_t moved = static_cast<std::size_t>(cc.condition - 1);  // conditions 1..3
    const double wanted = cc.condition == 2 ? kSize : cc.sign * kSize;
    std::array<double, 3> mean{};
    for (int seed : cc.seeds) {
        const auto payload = test::scratch("series_IV_c" + std::to_string(cc.condition) + "_" +
                                           std::to_string(cc.sign) + "_" + std::to_string(seed));
        const auto result =
            test::run_spec(increment_spec(cc.condition, cc.sign, seed, cc.wave), payload, control);
        const Measured m = measured_increments(payload, cc.condition, cc.wave);
        const std::array<double, 3> measures{m.dgamma, m.dgamma_p, m.dgamma_pp};
        SCOPED_TRACE("condition " + std::to_string(cc.condition) + " sign " +
                     std::to_string(cc.sign) + " seed " + std::to_string(seed) + ": dgamma " +
                     std::to_string(m.dgamma) + ", dgamma' D50 " + std::to_string(m.dgamma_p) +
                     ", dgamma'' D50^2 " + std::to_string(m.dgamma_pp));
        EXPECT_NEAR(measures[moved], wanted, 0.05 * kSize);
        EXPECT_TRUE(result.summary.contains("dsigma21"));
        for (std::size_t q = 0; q < 3; ++q) mean[q] += measures[q] / cc.seeds.size();
    }
    for (std::size_t q = 0; q < 3; ++q) {
        if (q == moved) continue;
        EXPECT_LT(std::abs(mean[q]), 0.05 * std::abs(mean[moved]))
            << "measure " << q << ", mean over " << cc.seeds.size() << " packings";
    }
}
}  // namespace

TEST(SeriesIVIncrement, ConditionOneAdvancesGammaAlone) {
    expect_only_the_requested_measure_moves({1, +1});
}
TEST(SeriesIVIncrement, ConditionTwoAdvancesTheGradientAlone) {
    expect_only_the_requested_measure_moves({2, +1});
}
// The second gradient's increment is the smallest displacement signal of the three: over seeds
// 1-6 one packing's dgamma ranged from -5.8 % to +5.1 % of it (the controller's slice-scale
// tracking noise, docs/physics.md), so four packings are averaged. n = 3: the increment lasts
// 2/k^2 times its size at the loading rate (3.7 here, against 8.4 at n = 2).
TEST(SeriesIVIncrement, ConditionThreeAdvancesTheSecondGradientAlone) {
    expect_only_the_requested_measure_moves({3, -1, {1, 2, 3, 4}, 3});
}

// What the reproduction reads as each condition's imposed increment (reproduce::
// imposed_increment) is the profile's measures at the reading levels, whatever the wave number,
// and is Table 1: one measure moves by the size (or the ratio times it), the others stay.
TEST(SeriesIVIncrement, TheReadingIncrementIsTableOneAtTheReadingLevels) {
    const double size = 2e-3, ratio = 0.4;
    const std::array<std::array<double, 3>, 5> table = {{{size, 0, 0},
                                                         {0, size, 0},
                                                         {0, 0, size},
                                                         {size, ratio * size, 0},
                                                         {-size, ratio * size, 0}}};
    for (int condition = 1; condition <= 5; ++condition)
        for (int sign : {1, -1}) {
            if (sign < 0 && condition != 1 && condition != 3) continue;
            protocol::LoadingParams p;
            p.series = protocol::Series::IV;
            p.condition = condition, p.sign = sign, p.size = size, p.gradient_ratio = ratio;
            const auto r = protocol::reading_increment(p);
            const auto& t = table[static_cast<std::size_t>(condition - 1)];
            const double sgn = condition == 1 || condition == 3 ? sign : 1.0;
            SCOPED_TRACE("condition " + std::to_string(condition) + " sign " +
                         std::to_string(sign));
            EXPECT_DOUBLE_EQ(r.dgamma, sgn * t[0]);
            EXPECT_DOUBLE_EQ(r.dgamma_p, t[1]);
            EXPECT_DOUBLE_EQ(r.dgamma_pp, sgn * t[2]);
            for (double k : {0.09, 0.37, 1.3}) {  // the profile's own measures at the level
                const auto inc = protocol::series_iv_increment(p, k);
                const double theta = std::asin(inc.sin_theta);
                EXPECT_NEAR(inc.dA - inc.dB * k * std::sin(theta), r.dgamma, 1e-12);
                EXPECT_NEAR(std::abs(inc.dB * k * k * std::cos(theta)), r.dgamma_p, 1e-12);
                EXPECT_NEAR(inc.dB * k * k * k * std::sin(theta), r.dgamma_pp, 1e-12);
            }
        }
}

// The increment is timed by its largest local strain: no level of the cell is sheared faster than
// the loading rate (condition 3 at n = 2 on the 10,020-disk cell strains some levels ~200 times its
// driving increment), and a hold takes the same time with the cell and profile at rest.
TEST(SeriesIVIncrement, NoLevelIsShearedFasterThanTheLoadingRate) {
    for (int condition = 1; condition <= 5; ++condition)
        for (bool hold : {false, true}) {
            protocol::LoadingParams p;
            p.series = protocol::Series::IV;
            p.rate = 1e-4;
            p.n = 2;
            p.gamma_o = 1e-3;
            p.condition = condition;
            p.size = 1e-3;
            p.hold = hold;
            const double l2 = 128.0, k = 2 * M_PI * p.n / l2;
            protocol::Loading loading(p, l2);
            const double dt = 0.01;
            while (loading.stage() == 0) loading.advance(dt, l2);
            SCOPED_TRACE("condition " + std::to_string(condition) + (hold ? " hold" : ""));
            const auto inc = protocol::series_iv_increment(p, k);
            double fastest = 0.0;  // |dgamma/dt| = |dA/dt - dB/dt k sin(theta)| over theta
            for (int j = 0; j < 360; ++j)
                fastest =
                    std::max(fastest, std::abs(loading.shear_rate() -
                                               loading.B_rate() * k * std::sin(j * M_PI / 180)));
            if (hold) {
                EXPECT_EQ(fastest, 0.0);
            } else {
                EXPECT_NEAR(fastest, p.rate, 1e-9 * p.rate);
                EXPECT_NEAR(loading.shear_rate() * inc.peak_strain(k) / p.rate, inc.dA, 1e-15);
            }
            const double A0 = loading.A(), B0 = loading.B();
            double t = 0.0;
            while (!loading.done()) loading.advance(dt, l2), t += dt;
            EXPECT_NEAR(t, inc.peak_strain(k) / p.rate, 1.01 * dt);
            EXPECT_NEAR(loading.A() - A0, hold ? 0.0 : inc.dA, 1e-3 * std::abs(inc.dA) + 1e-15);
            EXPECT_NEAR(loading.B() - B0, hold ? 0.0 : inc.dB, 1e-3 * std::abs(inc.dB) + 1e-15);
        }
}

// Conditions 4 and 5's uniform control takes their increment's time and dA with the profile at
// rest, so that the increment less the control is B1 |dgamma'| at the same rate and amplitude.
TEST(SeriesIVIncrement, UniformControlIsTheIncrementsShearAloneOverItsTime) {
    for (int condition : {4, 5}) {
        SCOPED_TRACE("condition " + std::to_string(condition));
        protocol::LoadingParams p;
        p.series = protocol::Series::IV;
        p.rate = 1e-4, p.n = 8, p.gamma_o = 1e-3, p.condition = condition, p.size = 5e-4;
        const double l2 = 128.0, k = 2 * M_PI * p.n / l2, dt = 0.01;
        double time[2] = {0, 0}, dA[2] = {0, 0}, dB[2] = {0, 0};
        for (bool control : {false, true}) {
            p.uniform_control = control;
            protocol::Loading loading(p, l2);
            while (loading.stage() == 0) loading.advance(dt, l2);
            const double A0 = loading.A(), B0 = loading.B();
            while (!loading.done()) loading.advance(dt, l2), time[control] += dt;
            dA[control] = loading.A() - A0, dB[control] = loading.B() - B0;
            EXPECT_NEAR(loading.increment_peak_strain(),
                        control ? p.size : protocol::series_iv_increment(p, k).peak_strain(k),
                        1e-15);
        }
        EXPECT_EQ(time[1], time[0]);
        EXPECT_NEAR(dA[1], dA[0], 1e-12);
        EXPECT_NE(dB[0], 0.0);
        EXPECT_EQ(dB[1], 0.0);
        EXPECT_NEAR(std::abs(dA[1]), p.size, 1e-3 * p.size);
    }
}

// Condition 3 reads where sin = 1 (dgamma = dA (1 - sin) = 0): one slice per wavelength when a
// centre lies on the level, the two beside it when it falls between them, never the band of
// |sin - 1| < sin(pi n / m) (five slices at n = 2 on 96), whose outer slices see dgamma ~ 0.07 dA.
// Conditions 2, 4 and 5 read where sin = 0: both crossings of each wavelength.
TEST(SeriesIVIncrement, ReadingLevelsAreTheSlicesOnTheLevel) {
    const int n = 2, m = 96;
    const double half = M_PI * n / m;
    auto count = [&](double phi, double sin_theta) {
        int c = 0;
        for (int j = 0; j < m; ++j)
            c += protocol::on_reading_level(2 * M_PI * n * (j + 0.5) / m - phi, sin_theta, half);
        return c;
    };
    const double centred = half - M_PI / 2;  // slice 0 at theta = pi/2
    EXPECT_EQ(count(centred, 1.0), n);
    EXPECT_EQ(count(0.0, 1.0), 2 * n);  // theta = pi/2 falls between slices 11 and 12
    EXPECT_EQ(count(centred, 0.0), 2 * n);
    EXPECT_EQ(count(0.0, 0.0), 4 * n);
    EXPECT_EQ(count(centred + 0.3 * half, 1.0), n);  // off centre: the nearest slice only
}

// A condition's hold measures from the particle field no increment of any measure, over the
// condition's own time and at its reading levels.
TEST(SeriesIVIncrement, AHoldMovesNoMeasure) {
    test::QuietControl control;
    auto spec = increment_spec(3, -1);
    spec["loading"]["increment"]["hold"] = true;
    const auto payload = test::scratch("series_IV_c3_hold");
    const auto result = test::run_spec(spec, payload, control);
    EXPECT_EQ(result.summary["increment_peak_strain"].get<double>(), 0.0);
    EXPECT_TRUE(result.summary.contains("dsigma21"));
    const Measured m = measured_increments(payload, 3);
    EXPECT_LT(std::abs(m.dgamma), 0.05 * kSize);
    EXPECT_LT(std::abs(m.dgamma_p), 0.05 * kSize);
    EXPECT_LT(std::abs(m.dgamma_pp), 0.05 * kSize);
}

namespace {
// A copy of the test cache's finished assemblies, without stored prefixes or points of uniform
// stages.
std::filesystem::path cache_without_prefixes(const std::string& name) {
    const auto cache =
        std::filesystem::path(DEMLAB_TEST_CACHE) / (name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(cache);
    std::filesystem::create_directories(cache);
    for (const auto& e : std::filesystem::directory_iterator(
             std::filesystem::path(DEMLAB_TEST_CACHE) / "assemblies")) {
        const std::string file = e.path().filename().string();
        std::error_code
            ec;  // files of parallel tests come and go: only the finished assemblies matter
        if (e.is_regular_file() && !file.starts_with("prefix-") && !file.starts_with("uniform-") &&
            file.find(".tmp") == std::string::npos && file.find(".gen.ckpt") == std::string::npos)
            std::filesystem::copy_file(e.path(), cache / file, ec);
    }
    return cache;
}
}  // namespace

TEST(SeriesIVIncrement, BranchesShareTheUniformStageAndEqualARunFromScratch) {
    test::QuietControl control;
    const auto first = test::scratch("series_IV_branch_a"),
               second = test::scratch("series_IV_branch_b");
    test::run_spec(increment_spec(4, 1), first, control);
    const auto branched = test::run_spec(increment_spec(5, 1), second, control);
    EXPECT_TRUE(branched.summary["series_iv_prefix_reused"].get<bool>());

    // The same condition from scratch: a cache with the assembly but no stored prefixes.
    const auto fresh_cache = cache_without_prefixes("no-prefix");
    run::Options o;
    o.payload = test::scratch("series_IV_branch_scratch");
    o.assembly_cache = fresh_cache;
    const auto scratch = run::execute(increment_spec(5, 1), o, control);
    EXPECT_FALSE(scratch.summary["series_iv_prefix_reused"].get<bool>());
    EXPECT_GT(scratch.summary["steps_this_attempt"].get<double>(),
              2.0 * branched.summary["steps_this_attempt"].get<double>());

    auto a = store::PayloadReader::open(second), b = store::PayloadReader::open(o.payload);
    int compared = 0;
    for (const auto& d : a.list()) {
        if (!d.path.starts_with("/timeseries/") && !d.path.starts_with("/profiles/")) continue;
        EXPECT_EQ(a.read(d.path).data, b.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_GT(compared, 30);
    EXPECT_EQ(branched.summary["dsigma21"], scratch.summary["dsigma21"]);
    std::filesystem::remove_all(fresh_cache);
}

// A kill while the uniform stage is being stored (the fault hook kills the run half-way through
// copying its partial into the cache) leaves no prefix for a later condition to take up: the next
// condition runs the stage itself and stores it whole, and the one after branches from that.
// Before, the prefix's checkpoint was written first and the partial copied in place after it, so
// the next condition took up the torn copy ("checkpoint not used, starting again").
TEST(SeriesIVIncrement, AKillWhileStoringThePrefixLeavesNoTornPrefix) {
    const auto cache = cache_without_prefixes("prefix-kill");
    auto run_in_cache = [&](int condition, const std::string& name, run::Control& control) {
        run::Options o;
        o.payload = test::scratch(name);
        o.assembly_cache = cache;
        return std::pair(run::execute(increment_spec(condition, 1), o, control), o.payload);
    };
    const int status = test::wait_status_of_child([&] {
        store::FaultPlan plan;
        plan.kill_in_copy_matching = "prefix-";
        store::arm_faults(plan);
        test::QuietControl doomed;
        run_in_cache(4, "series_IV_store_killed", doomed);
    });
    ASSERT_TRUE(test::killed_by_sigkill(status))
        << "the run was not killed while storing its prefix (exit status " << WEXITSTATUS(status)
        << ")";

    struct Notices : test::QuietControl {
        void on_notice(const std::string& m) override { notices += m + "\n"; }
        std::string notices;
    } after_kill, branching;
    const auto [first, first_payload] = run_in_cache(5, "series_IV_after_store_kill", after_kill);
    EXPECT_EQ(after_kill.notices.find("checkpoint not used"), std::string::npos)
        << after_kill.notices;
    EXPECT_FALSE(first.summary["series_iv_prefix_reused"].get<bool>());
    const auto [branch, branch_payload] =
        run_in_cache(5, "series_IV_branch_after_store_kill", branching);
    EXPECT_EQ(branching.notices.find("checkpoint not used"), std::string::npos)
        << branching.notices;
    EXPECT_TRUE(branch.summary["series_iv_prefix_reused"].get<bool>());

    auto a = store::PayloadReader::open(first_payload),
         b = store::PayloadReader::open(branch_payload);
    int compared = 0;
    for (const auto& d : a.list()) {
        if (!d.path.starts_with("/timeseries/") && !d.path.starts_with("/profiles/")) continue;
        EXPECT_EQ(a.read(d.path).data, b.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_GT(compared, 30);
    std::filesystem::remove_all(cache);
}

// Requests that differ only in gamma_o share the uniform stage up to the smaller one: the larger
// continues from the point the smaller stored one step before its stage ended, and equals a run
// from scratch bit for bit, its summary's physics included (the worst tracking errors are judged
// over the last 80 % of its own stage, not of the smaller's). A request whose gamma_o lies before
// every stored point runs the stage from zero; one between two takes the earlier.
TEST(SeriesIVIncrement, ALargerGammaOContinuesTheStageOfASmallerOneAndEqualsARunFromScratch) {
    test::QuietControl control;
    auto run_in = [&](const std::filesystem::path& cache, double gamma_o, const std::string& name) {
        nlohmann::json spec = increment_spec(4, 1);
        spec["loading"]["gamma_o"] = gamma_o;
        run::Options o;
        o.payload = test::scratch(name);
        o.assembly_cache = cache;
        return std::pair(run::execute(test::canonical(spec), o, control), o.payload);
    };
    const auto reused = [](const run::Result& r) {
        return r.summary["series_iv_uniform_stage_steps_reused"].get<std::int64_t>();
    };
    const auto cache = cache_without_prefixes("uniform-stage");
    const auto [low, low_payload] = run_in(cache, 0.0005, "uniform_stage_low");
    EXPECT_EQ(reused(low), 0);
    const auto [high, high_payload] = run_in(cache, 0.004, "uniform_stage_high");
    EXPECT_GT(reused(high), 0);
    EXPECT_FALSE(high.summary["resumed"].get<bool>());
    EXPECT_FALSE(high.summary["series_iv_prefix_reused"].get<bool>());

    const auto fresh_cache = cache_without_prefixes("uniform-stage-scratch");
    const auto [scratch, scratch_payload] = run_in(fresh_cache, 0.004, "uniform_stage_scratch");
    EXPECT_EQ(reused(scratch), 0);
    EXPECT_EQ(high.summary["steps_this_attempt"].get<std::int64_t>() + reused(high),
              scratch.summary["steps_this_attempt"].get<std::int64_t>());
    // The point is the step before the one that ended the smaller request's stage (its first
    // row of the increment).
    const auto stage_steps = [](const std::filesystem::path& payload) {
        auto r = store::PayloadReader::open(payload);
        const auto stage = r.read("/timeseries/stage").data, step = r.read("/timeseries/step").data;
        for (std::size_t k = 0; k < stage.size(); ++k)
            if (stage[k] == 1.0) return static_cast<std::int64_t>(step[k] - step[0]);
        return std::int64_t{-1};
    };
    EXPECT_EQ(reused(high), stage_steps(low_payload) - 1);
    auto a = store::PayloadReader::open(high_payload),
         b = store::PayloadReader::open(scratch_payload);
    int compared = 0;
    for (const auto& d : b.list()) {
        if (!d.path.starts_with("/timeseries/") && !d.path.starts_with("/profiles/") &&
            !d.path.starts_with("/assembly/"))
            continue;
        EXPECT_EQ(a.read(d.path).data, b.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_GT(compared, 30);
    for (const char* key : {"steps", "peak_sigma21", "sigma21_final", "dsigma21",
                            "max_tracking_error", "max_node_tracking_error", "final_tracking_error",
                            "max_slab_residual", "volumetric_strain_final"})
        EXPECT_EQ(high.summary[key], scratch.summary[key]) << key;

    const auto [lower, lower_payload] = run_in(cache, 0.0004, "uniform_stage_lower");
    EXPECT_EQ(reused(lower), 0);
    const auto [middle, middle_payload] = run_in(cache, 0.003, "uniform_stage_middle");
    EXPECT_EQ(reused(middle), reused(high));  // the point of 0.0005, not the one of 0.004
    std::filesystem::remove_all(cache);
    std::filesystem::remove_all(fresh_cache);
}

// The rule the test above needs, where its runs cannot show it (their worst tracking rows come
// late in the stage): a continued uniform stage judges its rows against the continuing request's
// end. A row that a smaller gamma_o judged (past 20 % of its stage) but that lies before 20 % of
// the larger one's does not count, and the rows travel with the checkpoint.
TEST(SeriesIVIncrement, AContinuedUniformStageJudgesItsRowsAgainstItsOwnEnd) {
    const nlohmann::json canonical = increment_spec(4, 1);
    const auto spec = spec::parse_experiment(canonical);
    auto writer = store::PayloadWriter::create(
        test::scratch("uniform_stage_judged"),
        {canonical.dump(), spec::spec_hash(canonical), 1, "test", "IV", ""});
    run::Recorder recorder(spec, writer);
    // Saved in the uniform stage of gamma_o = 5e-4: the scalars (worst tracking 0.5 and 0.4 from
    // the row at 1e-4), then two rows of (lambda, tracking, node tracking), no void cells.
    const std::vector<double> saved = {0.0, 0.0, 0.0, 0.0,  0.1, 0.0, 0.5,  0.0, 0.0,
                                       0.0, 0.4, 6.0, 1e-4, 0.5, 0.4, 1e-3, 0.1, 0.05};
    recorder.restore(saved);
    EXPECT_EQ(recorder.save(), saved);
    recorder.judge_uniform_stage_against(4e-3);  // judged from 8e-4: the row at 1e-4 is not
    EXPECT_EQ(recorder.max_tracking_error(), 0.1);
    EXPECT_EQ(recorder.max_node_tracking_error(), 0.05);
    recorder.judge_uniform_stage_against(5e-4);
    EXPECT_EQ(recorder.max_tracking_error(), 0.5);
    EXPECT_EQ(recorder.max_node_tracking_error(), 0.4);
}

// The stored stages are bounded on disk (their keys hold the code version: an upgraded build or
// a spec no one runs again leaves them for good). A trim keeps the most recently used within the
// bound, a reuse counts as a use, and a request whose stages were trimmed runs them itself. A
// partial left without its checkpoint (a store that a kill cut short) goes once it is old.
TEST(SeriesIVIncrement, TheStoredStagesStayWithinTheirBoundTheLatestUsedKept) {
    namespace fs = std::filesystem;
    test::QuietControl control;
    const auto cache = cache_without_prefixes("stage-trim");
    auto spec_at = [](int condition, double gamma_o) {
        nlohmann::json spec = increment_spec(condition, 1);
        spec["loading"]["gamma_o"] = gamma_o;
        return test::canonical(spec);
    };
    auto run_in_cache = [&](const nlohmann::json& spec, const std::string& name) {
        run::Options o;
        o.payload = test::scratch(name);
        o.assembly_cache = cache;
        return run::execute(spec, o, control);
    };
    auto stage_checkpoints = [&] {
        std::vector<fs::path> out;
        for (const auto& e : fs::directory_iterator(cache)) {
            const std::string f = e.path().filename().string();
            if ((f.starts_with("prefix-") || f.starts_with("uniform-")) && f.ends_with(".ckpt"))
                out.push_back(e.path());
        }
        return out;
    };
    auto listing = [&] {  // for a failure's message
        std::string out = "\ncache " + cache.string() + ":";
        const auto now = fs::file_time_type::clock::now();
        for (const auto& e : fs::directory_iterator(cache))
            out += "\n  " + e.path().filename().string() + " " +
                   std::to_string(e.is_regular_file() ? e.file_size() : 0) + " B, " +
                   std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                      now - e.last_write_time())
                                      .count()) +
                   " ms old";
        return out;
    };
    run_in_cache(spec_at(4, 0.0005), "stage_trim_low");
    run_in_cache(spec_at(4, 0.001), "stage_trim_high");
    const auto stored = stage_checkpoints();
    ASSERT_EQ(stored.size(), 4u) << listing();  // a prefix and a uniform-stage point a gamma_o
    const auto earlier = fs::file_time_type::clock::now() - std::chrono::minutes(10);
    for (const auto& c : stored) fs::last_write_time(c, earlier);

    // A branch of the smaller gamma_o reuses its prefix: the one use since.
    const auto low = run::series_iv_prefix(cache, run::series_iv_prefix_key(spec_at(4, 0.0005)));
    const auto branch = run_in_cache(spec_at(5, 0.0005), "stage_trim_branch");
    ASSERT_TRUE(branch.summary["series_iv_prefix_reused"].get<bool>()) << listing();
    EXPECT_GT(fs::last_write_time(low.checkpoint), earlier) << listing();
    const std::uintmax_t low_bytes =
        fs::file_size(low.checkpoint) + fs::file_size(store::partial_path_for(low.payload));

    // Orphaned partials of stores cut short: one old, one of a store that may be in progress.
    const std::string old_orphan = "prefix-" + std::string(64, 'c') + ".h5.partial",
                      new_orphan = "prefix-" + std::string(64, 'd') + ".h5.partial";
    std::ofstream(cache / old_orphan) << "x";
    std::ofstream(cache / new_orphan) << "x";
    fs::last_write_time(cache / old_orphan, earlier);
    std::size_t others = 0;  // the packings and anything else that is not a stage
    for (const auto& e : fs::directory_iterator(cache)) {
        const std::string f = e.path().filename().string();
        others += !f.starts_with("prefix-") && !f.starts_with("uniform-");
    }

    const std::string before = listing();
    const auto removed = run::trim_series_iv_stages(
        cache, low_bytes, fs::file_time_type::clock::now() - std::chrono::minutes(1));
    EXPECT_EQ(stage_checkpoints(), std::vector<fs::path>{low.checkpoint}) << before << listing();
    EXPECT_TRUE(fs::exists(store::partial_path_for(low.payload))) << before << listing();
    // Three stages' checkpoints and partials, and the old orphan.
    EXPECT_EQ(removed.size(), 7u) << before << listing();
    EXPECT_FALSE(fs::exists(cache / old_orphan));
    EXPECT_TRUE(fs::exists(cache / new_orphan));
    std::size_t left = 0;
    for (const auto& e : fs::directory_iterator(cache)) {
        const std::string f = e.path().filename().string();
        left += !f.starts_with("prefix-") && !f.starts_with("uniform-");
        if (f.starts_with("uniform-")) ADD_FAILURE() << f << " stayed";
    }
    EXPECT_EQ(left, others) << before << listing();

    // The larger gamma_o's stages are gone: its branch runs the stage itself, and still reuses
    // nothing it should not.
    const auto again = run_in_cache(spec_at(5, 0.001), "stage_trim_again");
    EXPECT_FALSE(again.summary["series_iv_prefix_reused"].get<bool>()) << listing();
    EXPECT_EQ(again.summary["series_iv_uniform_stage_steps_reused"].get<std::int64_t>(), 0)
        << listing();
    // Within a bound that holds them all, nothing goes.
    const std::string last = listing();
    EXPECT_EQ(
        run::trim_series_iv_stages(cache, std::uintmax_t{1} << 40, fs::file_time_type::clock::now())
            .size(),
        1u)
        << last;  // only the orphan, now old enough
    fs::remove_all(cache);
}
