// A constrained series has a quasi-static limit: as the loading slows, Series II's stresses settle
// and its fluctuation kinetic energy falls with the rate, as free shear's (Series I) does.
//
// Three 1,000-disk packings (seeds 1-3, pre-made in data/assemblies), Series II to 2 % at
// I = 1e-4, 3e-5 and 1e-5, and Series I at 1e-5. The body-force controller that this replaced (a
// PID with gains fixed in contact times, numerics.body_force.law "pid") fails every check below:
// its peak sigma21/p0 fell by 0.022 and then 0.038 between the rates (per packing, 0.034-0.041 in
// the second step), sigma21 at 0.5 % by 0.013 and 0.030, and its kinetic energy had a floor at
// 300 times Series I's (bench/constraint/rate_convergence.py; docs/physics.md). So does the
// projection law with its relaxation bounded at one inertial time instead of the default three
// (numerics.body_force.tracking_time 1): its kinetic energy stops falling with the rate, 17 times
// Series I's at 1e-5, and its peak falls by 0.0075 in the slow step.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numeric>

#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {
constexpr std::array<int, 3> kSeeds = {1, 2, 3};
constexpr std::array<double, 3> kRates = {1e-4, 3e-5, 1e-5};
constexpr double kGammaMax = 0.02;

struct Reading {
    double peak = 0.0, at_half_percent = 0.0, kinetic = 0.0, tracking = 0.0;
};

Reading run_at(const std::string& series, int seed, double rate) {
    nlohmann::json spec = {
        {"schema_version", 1},
        {"series", series},
        {"seed", seed},
        {"assembly", {{"generate", {{"particles", 1000}}}}},
        {"loading", {{"gamma_max", kGammaMax}, {"rate", {{"inertial_number", rate}}}}},
        {"outputs",
         {{"slices", 16}, {"profile_interval", kGammaMax}, {"timeseries_interval", 1e-4}}},
        // Two threads: the results do not depend on the count (BodyForceConstraint.
        // ResultsDoNotDependOnTheThreadCount), and this is the suite's longest test (~9 min
        // under the sanitizers on one core), which runs alone at the end of ctest -j2.
        {"numerics", {{"threads", 2}}},
    };
    test::QuietControl control;
    char name[64];
    std::snprintf(name, sizeof name, "rate_%s_%d_%g", series.c_str(), seed, rate);
    const auto payload = test::scratch(name);
    const auto result = test::run_spec(test::canonical(spec), payload, control);
    auto r = store::PayloadReader::open(payload);
    const auto lambda = r.read("/timeseries/lambda").data;
    const auto s21 = r.read("/timeseries/sigma21").data;
    const auto ke = r.read("/timeseries/kinetic_energy").data;
    Reading out;
    out.peak = *std::max_element(s21.begin(), s21.end());
    // sigma21 at 0.5 %: linear interpolation between the rows around it.
    for (std::size_t k = 1; k < lambda.size(); ++k)
        if (lambda[k] >= 0.005) {
            const double t = (0.005 - lambda[k - 1]) / (lambda[k] - lambda[k - 1]);
            out.at_half_percent = s21[k - 1] + t * (s21[k] - s21[k - 1]);
            break;
        }
    int late = 0;
    for (std::size_t k = 0; k < lambda.size(); ++k)
        if (lambda[k] >= 0.5 * kGammaMax) out.kinetic += ke[k], ++late;
    out.kinetic /= late;
    out.tracking = result.summary["final_tracking_error"].get<double>();
    return out;
}

double mean(const std::array<double, 3>& x) { return (x[0] + x[1] + x[2]) / 3.0; }
double standard_error(const std::array<double, 3>& x) {
    const double m = mean(x);
    double ss = 0.0;
    for (double v : x) ss += (v - m) * (v - m);
    return std::sqrt(ss / 2.0 / 3.0);
}
}  // namespace

TEST(ConstrainedRateConvergence, SeriesIIHasAQuasiStaticLimit) {
    std::array<std::array<Reading, 3>, 3> ii;  // [rate][seed]
    std::array<Reading, 3> free_shear;         // Series I at the slowest rate
    for (std::size_t s = 0; s < kSeeds.size(); ++s) {
        for (std::size_t k = 0; k < kRates.size(); ++k)
            ii[k][s] = run_at("II", kSeeds[s], kRates[k]);
        free_shear[s] = run_at("I", kSeeds[s], kRates.back());
    }
    // The stresses: the change from 3e-5 to 1e-5 is below 0.01 p0 (2 % of the peak; the pid's
    // was 0.038 and 0.030), and smaller than the change before it or, where both are at the
    // packings' noise, consistent with zero: inside the 95 % interval of its mean over the three
    // packings (Student's t, 2 degrees of freedom: 4.30 standard errors).
    constexpr double kT95TwoDof = 4.303;
    for (const auto& [what, field] :
         {std::pair{"peak sigma21/p0", &Reading::peak},
          std::pair{"sigma21/p0 at 0.5 %", &Reading::at_half_percent}}) {
        std::array<double, 3> fast{}, slow{};
        for (std::size_t s = 0; s < kSeeds.size(); ++s) {
            fast[s] = ii[0][s].*field - ii[1][s].*field;
            slow[s] = ii[1][s].*field - ii[2][s].*field;
        }
        std::printf("%s: 1e-4 -> 3e-5 %+.4f (se %.4f), 3e-5 -> 1e-5 %+.4f (se %.4f)\n", what,
                    mean(fast), standard_error(fast), mean(slow), standard_error(slow));
        EXPECT_LT(std::abs(mean(slow)), 0.01) << what;
        EXPECT_TRUE(std::abs(mean(slow)) < std::abs(mean(fast)) ||
                    std::abs(mean(slow)) < kT95TwoDof * standard_error(slow))
            << what << ": the step at the slow end grew and is not noise";
    }
    // The kinetic energy of the fluctuations falls with the rate, and at the slowest is within
    // ten times free shear's.
    std::array<double, 3> ke{};
    for (std::size_t k = 0; k < kRates.size(); ++k) {
        for (std::size_t s = 0; s < kSeeds.size(); ++s) ke[k] += ii[k][s].kinetic / 3.0;
        std::printf("I = %g: kinetic energy %.3g p0 D50^2\n", kRates[k], ke[k]);
    }
    double ke_free = 0.0;
    for (const Reading& r : free_shear) ke_free += r.kinetic / 3.0;
    std::printf("Series I at I = %g: %.3g (ratio %.2f)\n", kRates.back(), ke_free, ke[2] / ke_free);
    EXPECT_LT(ke[1], ke[0]);
    EXPECT_LT(ke[2], ke[1]);
    EXPECT_LT(ke[2], 10.0 * ke_free);
    // The profile is still held: the output slices' mean u1 within 1 % of gamma l2 at the end
    // (the pid law's 0.1-0.2 %, the projection's 0.1-0.3 % on these packings).
    for (std::size_t k = 0; k < kRates.size(); ++k)
        for (std::size_t s = 0; s < kSeeds.size(); ++s)
            EXPECT_LT(ii[k][s].tracking, 0.01) << "I = " << kRates[k] << ", seed " << kSeeds[s];
}
