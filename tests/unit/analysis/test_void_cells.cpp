// Void cells on hand-made periodic lattices (known V, E, F, valence, area) and the Green's theorem
// identity: the area-weighted sum of the cells' gradients is the cell's own gradient.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>

#include "analysis/void_cells.hpp"

namespace demlab::analysis {
namespace {

using Eigen::Matrix2d;
using Eigen::Vector2d;

// Index of the particle whose periodic image sits at x (tolerance 1e-9).
std::int32_t find_at(const VoidCellInput& in, const Vector2d& x) {
    for (std::size_t k = 0; k < in.positions.size(); ++k) {
        const auto [n1, n2] =
            image_shift(in.lattice, in.positions[k], in.positions[k], x - in.positions[k]);
        const Vector2d r = x - in.positions[k] - in.lattice.vector(n1, n2);
        if (r.norm() < 1e-9) return static_cast<std::int32_t>(k);
    }
    ADD_FAILURE() << "no particle at (" << x.x() << ", " << x.y() << ")";
    return 0;
}

// Joins i to the image of whichever particle sits at x_i + d.
void connect(VoidCellInput& in, std::int32_t i, const Vector2d& d) {
    const std::int32_t j = find_at(in, in.positions[i] + d);
    const auto [s1, s2] = image_shift(in.lattice, in.positions[i], in.positions[j], d);
    in.contacts.push_back({i, j, s1, s2});
}

// m x m unit squares; offset a whole number of spacings keeps the grid periodic.
VoidCellInput square_lattice(int m, double offset) {
    VoidCellInput in;
    in.lattice = {double(m), double(m), offset};
    for (int r = 0; r < m; ++r)
        for (int a = 0; a < m; ++a) in.positions.emplace_back(a + 0.25, r + 0.5);
    for (std::int32_t i = 0; i < m * m; ++i) {
        connect(in, i, {1.0, 0.0});
        connect(in, i, {0.0, 1.0});
    }
    in.displacements.assign(in.positions.size(), Vector2d::Zero());
    return in;
}

// m per row, rows (even count) sqrt(3)/2 apart, odd rows shifted by half a spacing.
VoidCellInput triangular_lattice(int m, int rows) {
    const double h = std::sqrt(3.0) / 2.0;
    VoidCellInput in;
    in.lattice = {double(m), rows * h, 0.0};
    for (int r = 0; r < rows; ++r)
        for (int a = 0; a < m; ++a) in.positions.emplace_back(a + 0.5 * (r % 2), r * h);
    for (std::int32_t i = 0; i < m * rows; ++i) {
        connect(in, i, {1.0, 0.0});
        connect(in, i, {0.5, h});
        connect(in, i, {-0.5, h});
    }
    in.displacements.assign(in.positions.size(), Vector2d::Zero());
    return in;
}

void expect_euler(const VoidCellGraph& g) {
    EXPECT_EQ(g.non_disc_faces, 0);
    EXPECT_EQ(static_cast<std::int64_t>(g.cells.size()), g.edges - g.vertices);
}

Matrix2d weighted_sum(const VoidCellGraph& g, double* area = nullptr) {
    Matrix2d s = Matrix2d::Zero();
    double a = 0.0;
    for (const VoidCell& c : g.cells) {
        s += c.area * c.gradient;
        a += c.area;
    }
    if (area) *area = a;
    return s;
}

TEST(VoidCells, SquareLatticeCountsAndShapes) {
    for (const double offset : {0.0, 1.0, -2.0}) {
        const VoidCellGraph g = build_void_cells(square_lattice(5, offset));
        EXPECT_EQ(g.vertices, 25);
        EXPECT_EQ(g.edges, 50);
        ASSERT_EQ(g.cells.size(), 25u) << "offset " << offset;
        expect_euler(g);
        for (const VoidCell& c : g.cells) {
            EXPECT_EQ(c.valence, 4);
            EXPECT_NEAR(c.area, 1.0, 1e-12);
            // Centres of the squares: x = a + 0.75, y = r + 1 (wrapped into the sheared cell).
            const double fx = c.centroid.x() - std::floor(c.centroid.x());
            EXPECT_NEAR(std::min(std::abs(fx - 0.75), 1 - std::abs(fx - 0.75)), 0.0, 1e-9);
            EXPECT_NEAR(c.centroid.y() - std::round(c.centroid.y()), 0.0, 1e-9);
        }
    }
}

TEST(VoidCells, TriangularLatticeCountsAndShapes) {
    const VoidCellGraph g = build_void_cells(triangular_lattice(6, 4));
    EXPECT_EQ(g.vertices, 24);
    EXPECT_EQ(g.edges, 72);
    ASSERT_EQ(g.cells.size(), 48u);
    expect_euler(g);
    for (const VoidCell& c : g.cells) {
        EXPECT_EQ(c.valence, 3);
        EXPECT_NEAR(c.area, std::sqrt(3.0) / 4.0, 1e-12);
    }
}

TEST(VoidCells, DuplicateContactsCountOnce) {
    VoidCellInput in = square_lattice(4, 0.0);
    const std::size_t n = in.contacts.size();
    for (std::size_t k = 0; k < n; ++k) {
        const GraphContact e = in.contacts[k];
        in.contacts.push_back({e.j, e.i, -e.shift1, -e.shift2});
    }
    const VoidCellGraph g = build_void_cells(in);
    EXPECT_EQ(g.edges, 32);
    EXPECT_EQ(g.cells.size(), 16u);
}

// A jittered triangular lattice in a sheared cell: a generic planar graph on the torus.
VoidCellInput jittered(std::mt19937_64& rng) {
    VoidCellInput in = triangular_lattice(8, 6);
    std::uniform_real_distribution<double> jitter(-0.12, 0.12);
    for (auto& x : in.positions) x += Vector2d(jitter(rng), jitter(rng));
    // Shear the cell and the particles together (x -> x + 0.3 y e1 keeps the graph planar).
    const double shear = 0.3;
    in.lattice.offset = shear * in.lattice.l2;
    for (auto& x : in.positions) x.x() += shear * x.y();
    // The contacts' shifts count lattice vectors, which the shear maps onto the new basis.
    return in;
}

TEST(VoidCells, AffineFieldGivesItsGradientInEveryCell) {
    std::mt19937_64 rng(7);
    VoidCellInput in = jittered(rng);
    Matrix2d G;
    G << 1.3e-3, -2.1e-3, 0.7e-3, -0.4e-3;
    in.cell_gradient = G;
    for (std::size_t k = 0; k < in.positions.size(); ++k) in.displacements[k] = G * in.positions[k];
    const VoidCellGraph g = build_void_cells(in);
    expect_euler(g);
    ASSERT_EQ(g.cells.size(), 96u);
    for (const VoidCell& c : g.cells) EXPECT_LT((c.gradient - G).norm(), 1e-12 * G.norm());
    double area = 0.0;
    const Matrix2d s = weighted_sum(g, &area);
    const double cell_area = in.lattice.l1 * in.lattice.l2;
    EXPECT_NEAR(area, cell_area, 1e-12 * cell_area);
    EXPECT_LT((s / cell_area - G).norm(), 1e-12 * G.norm());
}

TEST(VoidCells, RandomFieldSumsToTheCellGradient) {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 1e-3);
    for (int trial = 0; trial < 5; ++trial) {
        VoidCellInput in = jittered(rng);
        Matrix2d G;
        G << noise(rng), noise(rng), noise(rng), noise(rng);
        in.cell_gradient = G;
        for (auto& u : in.displacements) u = Vector2d(noise(rng), noise(rng));
        const VoidCellGraph g = build_void_cells(in);
        expect_euler(g);
        const double cell_area = in.lattice.l1 * in.lattice.l2;
        const Matrix2d mean = weighted_sum(g) / cell_area;
        EXPECT_LT((mean - G).norm(), 1e-12 * G.norm()) << "trial " << trial;
        // The field is far from affine: single cells are nowhere near G.
        double spread = 0.0;
        for (const VoidCell& c : g.cells) spread = std::max(spread, (c.gradient - G).norm());
        EXPECT_GT(spread, G.norm());
    }
}

TEST(VoidCells, RattlersAndDanglingChainsArePruned) {
    VoidCellInput in = square_lattice(4, 0.0);
    const auto base = static_cast<std::int32_t>(in.positions.size());
    in.positions.emplace_back(0.75, 0.9);  // rattler: no contact
    in.positions.emplace_back(1.5, 1.2);   // chain: particle 5 -> base+1 -> base+2
    in.positions.emplace_back(1.8, 1.0);
    in.contacts.push_back({5, base + 1, 0, 0});
    in.contacts.push_back({base + 1, base + 2, 0, 0});
    in.displacements.assign(in.positions.size(), Vector2d(0.01, -0.02));
    const VoidCellGraph g = build_void_cells(in);
    EXPECT_EQ(g.vertices, 16);
    EXPECT_EQ(g.edges, 32);
    EXPECT_EQ(g.pruned_vertices, 3);
    EXPECT_EQ(g.pruned_edges, 2);
    ASSERT_EQ(g.cells.size(), 16u);
    for (const VoidCell& c : g.cells) {
        EXPECT_EQ(c.valence, 4);
        for (const auto p : c.particles) EXPECT_LT(p, base);
    }
}

TEST(VoidCells, AChainAloneLeavesNothing) {
    VoidCellInput in;
    in.lattice = {10.0, 10.0, 0.0};
    for (int k = 0; k < 4; ++k) in.positions.emplace_back(1.0 + k, 5.0);
    for (std::int32_t k = 0; k < 3; ++k) in.contacts.push_back({k, k + 1, 0, 0});
    in.displacements.assign(4, Vector2d::Zero());
    const VoidCellGraph g = build_void_cells(in);
    EXPECT_EQ(g.vertices, 0);
    EXPECT_TRUE(g.cells.empty());
}

std::string error_of(const VoidCellInput& in) {
    try {
        build_void_cells(in);
    } catch (const VoidCellError& e) {
        return e.what();
    }
    return "";
}

TEST(VoidCells, BadInputIsRefusedNamingTheField) {
    const VoidCellInput good = square_lattice(3, 0.0);
    VoidCellInput in = good;
    in.contacts[4].j = 9;
    EXPECT_NE(error_of(in).find("contacts[4].j = 9"), std::string::npos) << error_of(in);
    in = good;
    in.contacts[2].i = -1;
    EXPECT_NE(error_of(in).find("contacts[2].i"), std::string::npos);
    in = good;
    in.contacts[0] = {1, 1, 0, 0};
    EXPECT_NE(error_of(in).find("contacts[0]"), std::string::npos);
    in = good;
    in.lattice.l1 = 0.0;
    EXPECT_NE(error_of(in).find("lattice.l1"), std::string::npos);
    in = good;
    in.lattice.l2 = -3.0;
    EXPECT_NE(error_of(in).find("lattice.l2"), std::string::npos);
    in = good;
    in.displacements.pop_back();
    EXPECT_NE(error_of(in).find("displacements"), std::string::npos);
    in = good;
    in.positions[3].x() = NAN;
    EXPECT_NE(error_of(in).find("positions[3]"), std::string::npos);
}

}  // namespace
}  // namespace demlab::analysis
