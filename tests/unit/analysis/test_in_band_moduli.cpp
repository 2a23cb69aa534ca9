// §6.2.1's in-band moduli from a phase plot of dγ against dγ″: on a band built from known moduli
// (a core with G^ep,+ and B2^ep,−, flanks with B2^ep,+, a quiet rest of the cell) the fit gives
// them back, and a region with too few slices gives none.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "analysis/in_band_moduli.hpp"

using namespace demlab::analysis;

namespace {
constexpr double kDsigma = -0.053;  // band C's stress drop, p0

struct Band {
    std::vector<double> dgamma, dgamma_pp;
};

// 96 slices: `core` slices at dγ 0.045–0.06 on dσ = G dγ + B2− dγ″ (so dγ″ < 0), `flanks` at
// 0.015–0.04 on B2+ (dγ″ > 0), the rest at dγ = 0.001 with a dγ″ of either sign that the band
// rule must leave out.
Band band(int core, int flanks, double G, double B2_minus, double B2_plus) {
    Band b;
    for (int j = 0; j < 96; ++j) {
        double g = 0.001, pp = (j % 2 ? 1.0 : -1.0) * 1e-3;
        if (j < core) {
            g = 0.045 + 0.015 * j / std::max(1, core - 1);
            pp = (kDsigma - G * g) / B2_minus;
        } else if (j < core + flanks) {
            g = 0.015 + 0.025 * (j - core) / std::max(1, flanks - 1);
            pp = (kDsigma - G * g) / B2_plus;
        }
        b.dgamma.push_back(g);
        b.dgamma_pp.push_back(pp);
    }
    return b;
}
}  // namespace

TEST(InBandModuli, ABandOfKnownModuliGivesThemBack) {
    const Band b = band(6, 8, -1.2, -6.0, -30.0);
    const InBandModuli m = in_band_moduli(b.dgamma, b.dgamma_pp, kDsigma);
    EXPECT_EQ(m.core_slices, 6);
    EXPECT_EQ(m.flank_slices, 8);
    EXPECT_NEAR(m.G_core, -1.2, 1e-9);
    EXPECT_NEAR(m.B2_core, -6.0, 1e-9);
    EXPECT_NEAR(m.G_flanks, -1.2, 1e-9);
    EXPECT_NEAR(m.B2_flanks, -30.0, 1e-9);
}

TEST(InBandModuli, ARegionOfFewerThanThreeSlicesHasNoModuli) {
    const Band b = band(6, 2, -1.2, -6.0, -30.0);
    const InBandModuli m = in_band_moduli(b.dgamma, b.dgamma_pp, kDsigma);
    EXPECT_EQ(m.flank_slices, 2);
    EXPECT_TRUE(std::isnan(m.B2_flanks));
    EXPECT_NEAR(m.B2_core, -6.0, 1e-9);
    EXPECT_THROW(in_band_moduli(b.dgamma, std::vector<double>(3, 0.0), kDsigma),
                 std::invalid_argument);
}

TEST(InBandModuli, ASliceWithoutAValueIsLeftOutAndNoStressChangeGivesNothing) {
    Band b = band(6, 8, -1.2, -6.0, -30.0);
    b.dgamma[90] = NAN;  // in the quiet rest of the cell
    const InBandModuli m = in_band_moduli(b.dgamma, b.dgamma_pp, kDsigma);
    EXPECT_NEAR(m.B2_core, -6.0, 1e-9);
    EXPECT_NEAR(m.B2_flanks, -30.0, 1e-9);
    const InBandModuli none = in_band_moduli(b.dgamma, b.dgamma_pp, NAN);
    EXPECT_EQ(none.core_slices, 0);
    EXPECT_TRUE(std::isnan(none.G_core));
    EXPECT_TRUE(std::isnan(in_band_moduli({}, {}, kDsigma).B2_core));
}
