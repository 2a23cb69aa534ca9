// Invariances of the periodic, sheared cell: translation of the whole packing (across the seam
// and the side images) and mirror symmetry with reversed shear.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <vector>

#include "assembly/random.hpp"
#include "dem/simulation.hpp"

using namespace demlab::dem;

namespace {
struct Scene {
    std::vector<Disk> disks;
    Cell cell;
};

// Jittered lattice in reduced coordinates of a cell already sheared by A, so that contacts exist
// across the shifted seam. Radii overlap their neighbours slightly.
Scene sheared_scene(double shear) {
    demlab::assembly::Random rng(11);
    const int nx = 10, ny = 24;
    const Cell cell(10.0, 24.0, shear);
    Scene s{{}, cell};
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i) {
            const Vec2 x = cell.to_real((i + 0.5 + rng.uniform(-0.05, 0.05)) / nx,
                                        (j + 0.5 + rng.uniform(-0.05, 0.05)) / ny);
            s.disks.push_back({x.x, x.y, rng.uniform(0.45, 0.56)});
        }
    return s;
}

Simulation make(const Scene& s, double shear_rate) {
    ContactLaw law{1000.0, 1000.0, 0.5, 0.0, false};
    Numerics num;
    num.dt = 0.1 * std::sqrt(M_PI * 0.45 * 0.45 / 1000.0);
    num.local_damping = 0.1;
    Simulation sim(s.disks, s.cell, law, num);
    sim.control().mode11 = AxisMode::fixed;
    sim.control().mode22 = AxisMode::stress;
    sim.control().target22 = -1.0;
    sim.control().shear_rate = shear_rate;
    sim.control().max_rate = 1e-2;
    return sim;
}

std::map<int, Vec2> forces_by_id(const Simulation& sim) {
    std::map<int, Vec2> f;
    for (std::size_t i = 0; i < sim.size(); ++i) f[sim.ids()[i]] = sim.net_force(i);
    return f;
}

double mean_force(const Simulation& sim) { return sim.contact_stats().mean_contact_force; }
}  // namespace

TEST(Periodicity, ShiftingThePackingAcrossTheShearedSeamGivesTheSameForces) {
    for (double shear : {0.0, 0.37, 0.5, -0.81}) {
        const Scene base = sheared_scene(shear);
        Scene shifted = base;
        // Shift by more than a cell in both directions: every particle crosses the seam.
        for (auto& d : shifted.disks) {
            d.x += 13.3;
            d.y += 31.7;
        }
        Simulation a = make(base, 1e-3), b = make(shifted, 1e-3);
        a.run(20);
        b.run(20);
        ASSERT_GT(a.contact_stats().contacts, 100);
        const auto fa = forces_by_id(a), fb = forces_by_id(b);
        const double scale = mean_force(a);
        for (const auto& [id, f] : fa) {
            EXPECT_NEAR(f.x, fb.at(id).x, 1e-8 * scale) << "shear " << shear << " id " << id;
            EXPECT_NEAR(f.y, fb.at(id).y, 1e-8 * scale) << "shear " << shear << " id " << id;
        }
        EXPECT_NEAR(a.contact_stress().s21, b.contact_stress().s21, 1e-10);
        EXPECT_NEAR(a.contact_stress().s22, b.contact_stress().s22, 1e-10);
    }
}

TEST(Mirror, MirroringX1AndReversingTheShearNegatesSigma21) {
    const Scene base = sheared_scene(0.2);
    Scene mirror{base.disks, Cell(base.cell.l1(), base.cell.l2(), -0.2)};
    for (auto& d : mirror.disks) d.x = -d.x;
    Simulation a = make(base, 2e-3), b = make(mirror, -2e-3);
    // A short horizon: the dynamics amplifies round-off, so over long runs only statistics agree.
    for (int k = 0; k < 10; ++k) {
        a.run(10);
        b.run(10);
        const Stress sa = a.contact_stress(), sb = b.contact_stress();
        EXPECT_NEAR(sa.s21, -sb.s21, 1e-9) << "after " << a.steps() << " steps";
        EXPECT_NEAR(sa.s22, sb.s22, 1e-9);
        EXPECT_NEAR(sa.s11, sb.s11, 1e-9);
    }
    EXPECT_GT(std::abs(a.contact_stress().s21), 1e-3);  // the check is not vacuous
}
