// Series II's modulus over strain windows (SmallStrain::windows): on a curve with a known shape
// each window's slope and secant are exact, and a window the runs do not reach is left out.
#include <gtest/gtest.h>

#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {
namespace {

// σ21/p0 = a γ − b γ², sampled every h from 0: over a window [0, w] on that grid the least-squares
// slope is a − b w (the slope of γ² on a uniform grid is twice its mean, w), and the secant at w
// is a − b w too. Like a run's outputs, the samples land a hair past the multiples of h.
PayloadData softening_run(double a, double b, double h, double gamma_max) {
    PayloadData r;
    for (int i = 0; i * h <= gamma_max * (1 + 1e-9); ++i) {
        const double g = i * h * (1 + 1e-6);
        r.gamma.push_back(g);
        r.sigma21.push_back(a * g - b * g * g);
    }
    return r;
}

TEST(ModulusWindows, SlopeAndSecantOfASofteningCurveAreExactAndUnreachedWindowsAreLeftOut) {
    ScaleSettings s = settings_for(Scale::tiny);
    const double limit = s.small_strain_limit, h = limit / 10;
    const double a = 280.0, b = 5e4;  // G' 280 at γ = 0, 180 at 2e-3
    // Two runs; the second stops at the limit, so only the windows up to it have two samples.
    const std::vector<PayloadData> runs = {softening_run(a, b, h, 4 * limit),
                                           softening_run(a, b, h, limit)};
    const SmallStrain out = measure_small_strain(runs, {}, s);
    ASSERT_EQ(out.windows.size(), std::size(kModulusWindowFactors));
    for (const ModulusWindow& w : out.windows) {
        SCOPED_TRACE(w.strain);
        EXPECT_NEAR(w.slope.mean, a - b * w.strain, 1e-6 * a);
        EXPECT_NEAR(w.secant.mean, a - b * w.strain, 1e-6 * a);
        EXPECT_EQ(w.slope.n, w.strain <= limit * (1 + 1e-9) ? 2 : 1);
    }
    // A window beyond every run is not reported rather than reported as NaN.
    const SmallStrain short_runs = measure_small_strain({softening_run(a, b, h, limit)}, {}, s);
    EXPECT_EQ(short_runs.windows.size(), 3u);
}

}  // namespace
}  // namespace demlab::reproduce
