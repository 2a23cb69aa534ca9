// Microband measures on synthetic shearing fields of known band thickness and spacing.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "analysis/microbands.hpp"

namespace demlab::analysis {
namespace {

// Square cells of side a; bands of thickness t every lambda along x2 shear at 1 + boost.
std::vector<ShearCell> banded(double l1, double l2, double a, double t, double lambda,
                              double boost) {
    std::vector<ShearCell> cells;
    for (double y = 0.5 * a; y < l2; y += a)
        for (double x = 0.5 * a; x < l1; x += a) {
            const bool in_band = std::fmod(y, lambda) < t;
            cells.push_back({a * a, x, y, in_band ? 1.0 + boost : 1.0 - boost * t / (lambda - t)});
        }
    return cells;
}

TEST(Microbands, BandsOfKnownThicknessAndSpacing) {
    const double l1 = 10, l2 = 40, t = 1.5, lambda = 5.0;
    const auto cells = banded(l1, l2, 0.25, t, lambda, 4.0);
    const MicrobandMeasures m = microband_measures(cells, l1, l2, 0.0);
    EXPECT_NEAR(m.mean_ratio, 1.0, 1e-12);
    EXPECT_NEAR(m.area_fraction_above[0], t / lambda, 1e-9);
    EXPECT_NEAR(m.area_fraction_above[1], t / lambda, 1e-9);
    EXPECT_NEAR(m.spacing, lambda, 0.15);
    EXPECT_NEAR(m.thickness, t, 0.2);
    EXPECT_NEAR(m.correlation[0], 1.0, 1e-12);
}

TEST(Microbands, BandsInAShearedCellWithCoarseCells) {
    // Cells of 1 D50 (about a void's size) in a cell with a Lees-Edwards offset.
    const double l1 = 12, l2 = 48, t = 2.0, lambda = 8.0, off = 1.0;
    auto cells = banded(l1, l2, 1.0, t, lambda, 3.0);
    for (auto& c : cells) c.x1 = std::fmod(c.x1 + off * c.x2 / l2, l1);  // into the sheared cell
    const MicrobandMeasures m = microband_measures(cells, l1, l2, off);
    EXPECT_NEAR(m.spacing, lambda, 0.3);
    EXPECT_NEAR(m.thickness, t, 0.4);
}

TEST(Microbands, UniformFieldHasNoPattern) {
    std::vector<ShearCell> cells = banded(8, 20, 0.5, 1.0, 5.0, 0.0);
    const MicrobandMeasures m = microband_measures(cells, 8, 20, 0.0);
    EXPECT_EQ(m.area_fraction_above[0], 0.0);
    EXPECT_NEAR(m.std_ratio, 0.0, 1e-12);
    EXPECT_TRUE(std::isnan(m.spacing));
}

TEST(Microbands, BadInputIsRefused) {
    std::vector<ShearCell> cells = banded(8, 20, 0.5, 1.0, 5.0, 1.0);
    EXPECT_THROW(microband_measures({}, 8, 20, 0.0), std::invalid_argument);
    EXPECT_THROW(microband_measures(cells, 0.0, 20, 0.0), std::invalid_argument);
    cells[3].area = 0.0;
    try {
        microband_measures(cells, 8, 20, 0.0);
        FAIL();
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("cells[3]"), std::string::npos);
    }
}

// --- microband_axes: orientation and thickness normal to the bands ---

// Exact band geometry of the phase ψ = k1 s1 + k2 s2 on the cell (l1, l2, offset): s2 = x2/l2,
// s1 = (x1 − offset s2)/l1, so ∇ψ = (k1/l1, (k2 − k1 offset/l1)/l2), the normal period is 1/|∇ψ|
// and the bands run at 90° to ∇ψ.
struct BandGeometry {
    double theta = 0.0, spacing = 0.0;
};
BandGeometry geometry(double l1, double l2, double off, int k1, int k2) {
    const double g1 = k1 / l1, g2 = (k2 - k1 * off / l1) / l2;
    double theta = std::atan2(g2, g1) * 180.0 / std::acos(-1.0) - 90.0;
    while (theta <= -90.0) theta += 180.0;
    while (theta > 90.0) theta -= 180.0;
    return {theta, 1.0 / std::hypot(g1, g2)};
}

double angle_gap(double a, double b) {  // degrees, modulo 180
    double d = std::fmod(std::abs(a - b), 180.0);
    return std::min(d, 180.0 - d);
}

// Cells on a jittered lattice of step about a over the sheared cell (centroids wrapped into
// [0, l1) × [0, l2)); ratio(s1, s2) gives each its shearing.
template <class Ratio>
std::vector<ShearCell> lattice(double l1, double l2, double off, double a, unsigned seed,
                               Ratio ratio) {
    const int n1 = static_cast<int>(std::lround(l1 / a)),
              n2 = static_cast<int>(std::lround(l2 / a));
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> jitter(-0.3, 0.3);
    std::vector<ShearCell> cells;
    for (int j = 0; j < n2; ++j)
        for (int i = 0; i < n1; ++i) {
            const double s1 = (i + 0.5 + jitter(rng)) / n1, s2 = (j + 0.5 + jitter(rng)) / n2;
            double x1 = std::fmod(l1 * s1 + off * s2, l1);
            if (x1 < 0) x1 += l1;
            cells.push_back({l1 * l2 / (n1 * n2), x1, l2 * s2, ratio(s1, s2)});
        }
    return cells;
}

// Bands of normal thickness t along the phase k1 s1 + k2 s2 shear at 4, the rest at 0.5.
std::vector<ShearCell> inclined(double l1, double l2, double off, double a, int k1, int k2,
                                double t) {
    const double share = t / geometry(l1, l2, off, k1, k2).spacing;
    return lattice(l1, l2, off, a, 7, [=](double s1, double s2) {
        const double psi = k1 * s1 + k2 * s2;
        return psi - std::floor(psi) < share ? 4.0 : 0.5;
    });
}

struct InclinedCase {
    double l1, l2, off;
    int k1, k2;
    double t;
    const char* name;
};

class MicrobandAxesInclined : public ::testing::TestWithParam<InclinedCase> {};

TEST_P(MicrobandAxesInclined, ThetaAndNormalThicknessOfKnownBands) {
    const InclinedCase c = GetParam();
    const BandGeometry g = geometry(c.l1, c.l2, c.off, c.k1, c.k2);
    const auto cells = inclined(c.l1, c.l2, c.off, 0.4, c.k1, c.k2, c.t);
    MicrobandAxesOptions o;
    o.permutations = 2;
    const MicrobandAxes m = microband_axes(cells, c.l1, c.l2, c.off, o);
    SCOPED_TRACE("theta " + std::to_string(g.theta) + ", spacing " + std::to_string(g.spacing));
    EXPECT_LT(angle_gap(m.theta, g.theta), 3.0) << m.theta;
    EXPECT_NEAR(m.area_share, c.t / g.spacing, 0.03);
    EXPECT_NEAR(m.thickness_normal, c.t, 0.1 * c.t);
    EXPECT_NEAR(m.fwhm_normal, c.t * (1 - c.t / g.spacing), 0.1 * c.t);
    // Endless straight bands: C stays near 1 along them.
    EXPECT_TRUE(m.along_truncated);
    EXPECT_GT(m.anisotropy, 4.0);
    EXPECT_LT(m.null_anisotropy, 1.4);
    EXPECT_LT(m.null_thickness_normal, 0.6 * c.t);
}

INSTANTIATE_TEST_SUITE_P(
    Orientations, MicrobandAxesInclined,
    ::testing::Values(InclinedCase{48, 48, 0, -4, 7, 2.0, "theta30"},
                      InclinedCase{48, 48, 0, -5, 5, 2.0, "theta45"},
                      InclinedCase{48, 48, 0, -7, 4, 1.5, "theta60"},
                      InclinedCase{48, 48, 0, 8, 0, 2.0, "theta90"},
                      InclinedCase{48, 48, 0, 4, 7, 2.5, "thetaMinus30"},
                      InclinedCase{48, 48, 0, 0, 8, 2.0, "theta0"},
                      InclinedCase{40, 80, 6.5, -3, 12, 2.0, "shearedTheta26"},
                      InclinedCase{40, 80, -9, 5, 6, 1.5, "shearedThetaMinus55"}),
    [](const ::testing::TestParamInfo<InclinedCase>& info) { return info.param.name; });

TEST(MicrobandAxes, IsotropicRandomFieldMatchesItsNull) {
    // Independent ratios on the Voronoi cells of uniform random points (a lattice's cells would
    // carry its square symmetry into C), about a void's size: the cell size sets C, in no
    // direction.
    const double l1 = 50, l2 = 120, off = -0.8;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> ratio(1.0, 0.3);
    std::vector<ShearCell> cells(9375);
    for (ShearCell& c : cells) {
        c.x1 = l1 * u(rng), c.x2 = l2 * u(rng);
        c.area = l1 * l2 / static_cast<double>(cells.size());
        c.ratio = ratio(rng);
    }
    const MicrobandAxes m = microband_axes(cells, l1, l2, off);
    EXPECT_NEAR(m.anisotropy, 1.0, 0.1);
    EXPECT_FALSE(m.along_truncated);
    EXPECT_NEAR(m.null_anisotropy, 1.0, 0.1);
    EXPECT_NEAR(m.anisotropy, m.null_anisotropy, 0.05);
    EXPECT_GT(m.thickness_normal, 0.4);
    EXPECT_LT(m.thickness_normal, 1.2);
    EXPECT_NEAR(m.thickness_normal, m.null_thickness_normal, 0.06 * m.null_thickness_normal);
}

TEST(MicrobandAxes, ShortBandsOfVoidSizedCellsExceedTheirNull) {
    // 1 D50 cells, bands 2 D50 thick at 30° broken into 12 D50 pieces: thicker and longer than
    // what the cells alone give.
    const double l1 = 48, l2 = 96;
    const BandGeometry g = geometry(l1, l2, 0, -4, 14);
    const double share = 2.0 / g.spacing;
    const auto cells = lattice(l1, l2, 0, 1.0, 5, [&](double s1, double s2) {
        const double psi = -4 * s1 + 14 * s2;
        const double along = std::cos(g.theta * std::acos(-1.0) / 180) * l1 * s1 +
                             std::sin(g.theta * std::acos(-1.0) / 180) * l2 * s2;
        const bool gap = std::fmod(along + 1000.0, 16.0) > 12.0;
        return !gap && psi - std::floor(psi) < share ? 3.0 : 0.7;
    });
    const MicrobandAxes m = microband_axes(cells, l1, l2, 0);
    EXPECT_LT(angle_gap(m.theta, g.theta), 5.0) << m.theta;
    EXPECT_NEAR(m.thickness_normal, 2.0, 0.3);
    EXPECT_GT(m.thickness_normal, 1.5 * m.null_thickness_normal);
    EXPECT_GT(m.anisotropy, 2.0);
    EXPECT_GT(m.anisotropy, m.null_anisotropy + 10 * m.null_anisotropy_sd);
}

TEST(MicrobandAxes, NullIsDeterministicAndOldMeasuresUnchanged) {
    const auto cells = inclined(48, 48, 0, 0.5, -4, 7, 2.0);
    const MicrobandAxes a = microband_axes(cells, 48, 48, 0), b = microband_axes(cells, 48, 48, 0);
    EXPECT_EQ(a.null_thickness_normal, b.null_thickness_normal);
    EXPECT_EQ(a.null_anisotropy, b.null_anisotropy);
    MicrobandAxesOptions o;
    o.permutations = 0;
    const MicrobandAxes c = microband_axes(cells, 48, 48, 0, o);
    EXPECT_EQ(c.thickness_normal, a.thickness_normal);
    EXPECT_TRUE(std::isnan(c.null_thickness_normal));
}

TEST(MicrobandAxes, UniformFieldGivesNaN) {
    const auto cells = lattice(20, 20, 0, 0.5, 1, [](double, double) { return 1.0; });
    const MicrobandAxes m = microband_axes(cells, 20, 20, 0);
    EXPECT_TRUE(std::isnan(m.theta));
    EXPECT_TRUE(std::isnan(m.thickness_normal));
    EXPECT_TRUE(std::isnan(m.null_anisotropy));
}

void expect_refused(const std::vector<ShearCell>& cells, double l1, double l2, double off,
                    const MicrobandAxesOptions& o, const std::string& field) {
    try {
        microband_axes(cells, l1, l2, off, o);
        ADD_FAILURE() << "no exception for " << field;
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
}

TEST(MicrobandAxes, BadInputIsRefused) {
    const auto cells = lattice(10, 10, 0, 0.5, 1, [](double s1, double) { return s1; });
    const MicrobandAxesOptions ok;
    expect_refused({}, 10, 10, 0, ok, "cells");
    expect_refused(cells, 0, 10, 0, ok, "l1");
    expect_refused(cells, 10, -1, 0, ok, "l2");
    expect_refused(cells, 10, 10, std::nan(""), ok, "offset");
    MicrobandAxesOptions o = ok;
    o.grid = 0;
    expect_refused(cells, 10, 10, 0, o, "options.grid");
    o = ok;
    o.window = -1;
    expect_refused(cells, 10, 10, 0, o, "options.window");
    o = ok;
    o.permutations = -1;
    expect_refused(cells, 10, 10, 0, o, "options.permutations");
    auto bad = cells;
    bad[3].area = 0;
    expect_refused(bad, 10, 10, 0, ok, "cells[3].area");
    bad = cells;
    bad[2].x2 = std::nan("");
    expect_refused(bad, 10, 10, 0, ok, "cells[2]: centroid");
    bad = cells;
    bad[5].ratio = std::numeric_limits<double>::infinity();
    expect_refused(bad, 10, 10, 0, ok, "cells[5].ratio");
}

}  // namespace
}  // namespace demlab::analysis
