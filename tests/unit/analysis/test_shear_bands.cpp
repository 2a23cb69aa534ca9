// Series I band detection and tracking on synthetic strain profiles: a band that moves, two bands
// of which one stops, and a band across the periodic seam.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <stdexcept>

#include "analysis/shear_bands.hpp"

namespace demlab::analysis {
namespace {

constexpr double kL2 = 100.0;
constexpr int kSlices = 200;

double gauss(double x, double c, double sigma) {
    double d = std::fmod(std::abs(x - c), kL2);
    d = std::min(d, kL2 - d);
    return std::exp(-0.5 * d * d / (sigma * sigma));
}

// Rows every dg of mean strain; each row adds dg times a rate shape (normalised to mean 1) that
// may depend on the mean strain.
StrainProfiles accumulate(int rows, double dg,
                          const std::function<double(double x2, double g)>& rate) {
    StrainProfiles p;
    p.l2 = kL2;
    const double h = kL2 / kSlices;
    for (int k = 0; k < kSlices; ++k) p.x2.push_back((k + 0.5) * h);
    std::vector<double> g(kSlices, 0.0);
    p.gamma.push_back(g);
    p.mean_gamma.push_back(0.0);
    for (int r = 1; r < rows; ++r) {
        const double gm = (r - 0.5) * dg;
        std::vector<double> s(kSlices);
        double mean = 0.0;
        for (int k = 0; k < kSlices; ++k) mean += s[k] = rate(p.x2[k], gm);
        mean /= kSlices;
        for (int k = 0; k < kSlices; ++k) g[k] += dg * s[k] / mean;
        p.gamma.push_back(g);
        p.mean_gamma.push_back(r * dg);
    }
    return p;
}

TEST(ShearBands, OneBandThatMoves) {
    // Centre from 30 to 50 D50 over γ̄ = 0..2 %; σ = 4 D50 (FWHM 9.42), on a weak background.
    const auto p = accumulate(
        41, 5e-4, [](double x, double g) { return 0.2 + 3.0 * gauss(x, 30.0 + 1000.0 * g, 4.0); });
    const BandAnalysis a = find_bands(p, {0.001, 0.0005, 2.0, 5.0});
    ASSERT_EQ(a.tracks.size(), 1u);
    const BandTrack& t = a.tracks[0];
    EXPECT_TRUE(t.persistent);
    EXPECT_EQ(t.windows.size(), a.windows.size());
    EXPECT_NEAR(t.persistent_since, 0.0, 1e-12);
    for (std::size_t w = 0; w < a.windows.size(); ++w) {
        const double mid = 0.5 * (a.windows[w].gamma_start + a.windows[w].gamma_end);
        EXPECT_NEAR(t.positions[w], 30.0 + 1000.0 * mid, 0.3) << "window " << w;
    }
    EXPECT_NEAR(t.thicknesses.back(), 2.3548 * 4.0, 0.6);
}

TEST(ShearBands, TwoBandsOneStops) {
    // Band A at 20 D50 active until γ̄ = 1 %; band B at 70 D50 throughout.
    const auto p = accumulate(41, 5e-4, [](double x, double g) {
        return 0.2 + (g < 0.01 ? 3.0 * gauss(x, 20.0, 3.0) : 0.0) + 3.0 * gauss(x, 70.0, 3.0);
    });
    const BandAnalysis a = find_bands(p, {0.001, 0.0005, 2.0, 5.0});
    ASSERT_EQ(a.tracks.size(), 2u);
    const BandTrack& A = a.tracks[0].positions[0] < 50 ? a.tracks[0] : a.tracks[1];
    const BandTrack& B = a.tracks[0].positions[0] < 50 ? a.tracks[1] : a.tracks[0];
    EXPECT_FALSE(A.persistent);
    EXPECT_NEAR(A.last_active, 0.01, 0.001);  // the window that straddles its end may see it
    EXPECT_TRUE(B.persistent);
    EXPECT_NEAR(B.positions.back(), 70.0, 0.3);
    EXPECT_NEAR(A.positions.front(), 20.0, 0.3);
    // While A is active it takes half the localised shear: both bands are seen in those windows.
    EXPECT_EQ(a.windows.front().bands.size(), 2u);
    EXPECT_EQ(a.windows.back().bands.size(), 1u);
}

TEST(ShearBands, BandAcrossThePeriodicSeamIsOneBand) {
    const auto p =
        accumulate(11, 5e-4, [](double x, double) { return 0.2 + 3.0 * gauss(x, 1.0, 4.0); });
    const BandAnalysis a = find_bands(p, {0.002, 0.001, 2.0, 5.0});
    ASSERT_FALSE(a.windows.empty());
    for (const auto& w : a.windows) {
        ASSERT_EQ(w.bands.size(), 1u);
        const double pos = w.bands[0].position;
        EXPECT_LT(std::min(std::abs(pos - 1.0), kL2 - std::abs(pos - 1.0)), 0.3) << pos;
        EXPECT_NEAR(w.bands[0].thickness, 2.3548 * 4.0, 0.6);
    }
    ASSERT_EQ(a.tracks.size(), 1u);
    EXPECT_TRUE(a.tracks[0].persistent);
}

TEST(ShearBands, PhaseLoopOfABand) {
    const auto p =
        accumulate(11, 5e-4, [](double x, double) { return 0.2 + 3.0 * gauss(x, 50.0, 4.0); });
    const auto loop = phase_loop(p, 2, 10, 50.0, 12.0);
    ASSERT_GT(loop.size(), 10u);
    // Across the band dγ rises then falls: γ' goes positive then negative (a loop).
    double peak = 0.0, max_p = 0.0, min_p = 0.0;
    for (const auto& q : loop) {
        peak = std::max(peak, q.dgamma);
        max_p = std::max(max_p, q.dgamma_p);
        min_p = std::min(min_p, q.dgamma_p);
    }
    EXPECT_GT(peak, 3.0 * 8 * 5e-4);
    EXPECT_GT(max_p, 0.0);
    EXPECT_LT(min_p, 0.0);
    EXPECT_NEAR(loop.front().dgamma, loop.back().dgamma, 0.05 * peak);  // back to the far field
}

// The paper's statistic: the width of the band in the cumulative profile at a given mean strain,
// with a residual hump of an old band beside it and the band across the seam.
TEST(ShearBands, CumulativeBandThicknessIsTheFullWidthAtHalfHeightAboveTheMedian) {
    const double sigma = 20.0 / 2.354820045;  // FWHM 20 D50
    for (double centre : {40.0, 2.0}) {
        SCOPED_TRACE("centre " + std::to_string(centre));
        const auto p = accumulate(60, 5e-4, [&](double x2, double g) {
            const double old = g < 0.01 ? 3.0 * gauss(x2, centre + 50.0, 3.0) : 0.0;
            return 0.2 + old + (g >= 0.01 ? 4.0 * gauss(x2, centre, sigma) : 0.0);
        });
        const CumulativeBand b = cumulative_band(p, 0.025, centre + 3.0, 10.0);
        EXPECT_NEAR(b.gamma_mean, 0.025, 1e-12);
        EXPECT_NEAR(std::remainder(b.position - centre, kL2), 0.0, 0.5 * kL2 / kSlices + 1e-9);
        // The baseline sits above 0.2's share, so the width is that of the Gaussian at a level a
        // little above half its height: between 0.9 and 1 of 20.
        EXPECT_GT(b.thickness, 18.0);
        EXPECT_LT(b.thickness, 20.5);
        EXPECT_GT(b.peak, 2.0 * b.baseline);
    }
    const auto p = accumulate(10, 5e-4, [](double, double) { return 1.0; });
    EXPECT_THROW(cumulative_band(p, 0.025, 0.0, 10.0), std::invalid_argument);  // beyond the rows
}

TEST(ShearBands, BadInputIsRefused) {
    auto p = accumulate(5, 5e-4, [](double, double) { return 1.0; });
    EXPECT_TRUE(find_bands(p).tracks.empty());
    auto q = p;
    q.gamma[2].pop_back();
    EXPECT_THROW(find_bands(q), std::invalid_argument);
    q = p;
    q.mean_gamma[3] = q.mean_gamma[2];
    EXPECT_THROW(find_bands(q), std::invalid_argument);
    EXPECT_THROW(find_bands(p, {0.001, 0.0005, 0.5, 5.0}), std::invalid_argument);
    q = p;
    q.l2 = 0.0;
    EXPECT_THROW(find_bands(q), std::invalid_argument);
}

}  // namespace
}  // namespace demlab::analysis
