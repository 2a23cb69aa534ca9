// Microband measures on synthetic shearing fields of known band thickness and spacing.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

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

}  // namespace
}  // namespace demlab::analysis
