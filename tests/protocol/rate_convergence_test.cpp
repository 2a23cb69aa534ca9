// A constrained series has a quasi-static limit: as the loading slows, Series II's stresses settle
// and its fluctuation kinetic energy falls with the rate, as free shear's (Series I) does, and
// Series III's stress wave settles.
//
// Three 1,000-disk packings (seeds 1-3, pre-made in data/assemblies), Series II and III (n = 2)
// to 2 % at I = 1e-4, 3e-5 and 1e-5, and Series I at 1e-5. The body-force controller that this
// replaced (a PID with gains fixed in contact times, numerics.body_force.law "pid") fails every
// check below: its peak sigma21/p0 fell by 0.022 and then 0.038 between the rates (per packing,
// 0.034-0.041 in the second step), sigma21 at 0.5 % by 0.013 and 0.030, and its kinetic energy had
// a floor at 300 times Series I's (bench/constraint/rate_convergence.py; docs/physics.md). So does
// the projection law with its relaxation bounded at one inertial time instead of the default three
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

constexpr int kWaveN = 2;  // Series III's mode: wavelength ~20 D50 on these 40-D50 cells

struct Reading {
    double peak = 0.0, at_half_percent = 0.0, kinetic = 0.0, tracking = 0.0;
    double wave = 0.0;  ///< Series III: slice-stress amplitude on the mode, mean over 0.2-1.2 %
};

// Series III's measure (its cell-mean sigma21 is zero by symmetry): per profile row, the
// amplitude of the slice stress sigma21(x2)/p0 on cos and sin of 2 pi n x2 / l2, averaged over
// the hardening rows, 0.1-0.6 of gamma_max (bench/constraint/rate_convergence.py's "wave").
double wave_amplitude(store::PayloadReader& r) {
    const auto lambda = r.read("/profiles/lambda").data;
    const auto stress = r.read("/profiles/sigma21_strip");
    const auto x2 = r.read("/profiles/x2").data;
    const auto s22 = r.read("/timeseries/sigma22").data;
    const double p0 = -std::accumulate(s22.begin(), s22.end(), 0.0) / s22.size();
    const std::size_t slices = stress.dims.at(1);
    double sum = 0.0;
    int rows = 0;
    for (std::size_t k = 0; k < lambda.size(); ++k) {
        if (lambda[k] < 0.1 * kGammaMax || lambda[k] > 0.6 * kGammaMax) continue;
        const double l2 = (x2[k * slices + 1] - x2[k * slices]) * slices;
        double c = 0.0, s = 0.0;
        for (std::size_t j = 0; j < slices; ++j) {
            const double theta = 2.0 * M_PI * kWaveN * x2[k * slices + j] / l2;
            c += stress.data[k * slices + j] * std::cos(theta);
            s += stress.data[k * slices + j] * std::sin(theta);
        }
        sum += 2.0 * std::hypot(c, s) / slices / p0;
        ++rows;
    }
    return rows > 0 ? sum / rows : 0.0;
}

Reading run_at(const std::string& series, int seed, double rate) {
    const bool wave = series == "III";
    nlohmann::json spec = {
        {"schema_version", 1},
        {"series", series},
        {"seed", seed},
        // The stored packings, made with local damping (the default until 2026-12-25), on which
        // the figures above and the bounds below were measured. On FIRE's packings of the same
        // seeds, the default since, Series II's kinetic energy falls as well (2.4e-4, 1.35e-4,
        // 6.9e-5 p0 D50^2, below local damping's 1.1e-4 at 1e-5), but their Series I, a quench
        // that does not creep, is three times quieter (5.5e-6 against 1.5e-5), so the bound of
        // ten times Series I's reads 12.5 there (docs/physics.md).
        {"assembly", {{"generate", {{"particles", 1000}, {"relaxation", "local_damping"}}}}},
        {"loading", {{"gamma_max", kGammaMax}, {"rate", {{"inertial_number", rate}}}}},
        {"outputs",
         {{"slices", wave ? 32 : 16},
          {"profile_interval", wave ? kGammaMax / 20 : kGammaMax},
          {"timeseries_interval", 1e-4}}},
        // Two threads: the results do not depend on the count (BodyForceConstraint.
        // ResultsDoNotDependOnTheThreadCount), and this is the suite's longest test (~9 min
        // under the sanitizers on one core), which runs alone at the end of ctest -j2.
        {"numerics", {{"threads", 2}}},
    };
    if (wave) spec["loading"]["n"] = kWaveN;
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
    if (wave) out.wave = wave_amplitude(r);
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

// Series III on the same packings (n = 2): its stress wave settles as the loading slows. With the
// node errors relaxed over a fixed strain only (numerics.body_force.tracking_time 1000, the law
// before 2026-12-24) the step grew as the rate fell (+0.0042, then +0.0097 p0: the nodes were
// held ever more loosely while the packing crept at a rate of its own); with the relaxation time
// bounded at three inertial times it is +0.0043, then +0.0031 (bench/constraint/
// rate_convergence.py --series III --n 2, bench/results/rate_bound_2026-12-24.txt).
TEST(ConstrainedRateConvergence, SeriesIIIsStressWaveSettles) {
    std::array<std::array<Reading, 3>, 3> iii;  // [rate][seed]
    for (std::size_t s = 0; s < kSeeds.size(); ++s)
        for (std::size_t k = 0; k < kRates.size(); ++k)
            iii[k][s] = run_at("III", kSeeds[s], kRates[k]);
    std::array<double, 3> fast{}, slow{};
    for (std::size_t s = 0; s < kSeeds.size(); ++s) {
        fast[s] = iii[0][s].wave - iii[1][s].wave;
        slow[s] = iii[1][s].wave - iii[2][s].wave;
    }
    std::printf(
        "Series III wave %.4f p0: 1e-4 -> 3e-5 %+.4f (se %.4f), 3e-5 -> 1e-5 %+.4f (se %.4f)\n",
        iii[0][0].wave, mean(fast), standard_error(fast), mean(slow), standard_error(slow));
    // The slow step is under 1 % of the wave (~0.54 p0): the unbounded law's was 1.8 %.
    EXPECT_LT(std::abs(mean(slow)), 0.01 * iii[0][0].wave);
    EXPECT_TRUE(std::abs(mean(slow)) <= std::abs(mean(fast)) + standard_error(slow))
        << "the step at the slow end grew";
    // The profile is still held: the output slices' final tracking error within 10 % of B
    // (4.5-8.7 % on these packings with the bound, 4.5-9.7 % without).
    for (std::size_t k = 0; k < kRates.size(); ++k)
        for (std::size_t s = 0; s < kSeeds.size(); ++s)
            EXPECT_LT(iii[k][s].tracking, 0.1) << "I = " << kRates[k] << ", seed " << kSeeds[s];
}
