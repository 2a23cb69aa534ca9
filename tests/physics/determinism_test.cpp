// Determinism: thread-count independence, checkpoint/restore equivalence, golden regression.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>

#include "dem/simulation.hpp"
#include "support/golden.hpp"
#include "support/test_assembly.hpp"

using namespace demlab::dem;

namespace {
void expect_same_state(const Simulation& a, const Simulation& b) {
    ASSERT_EQ(a.size(), b.size());
    for (std::size_t i = 0; i < a.size(); ++i) {
        ASSERT_EQ(a.ids()[i], b.ids()[i]);
        ASSERT_EQ(a.unwrapped_position(i).x, b.unwrapped_position(i).x) << i;
        ASSERT_EQ(a.unwrapped_position(i).y, b.unwrapped_position(i).y) << i;
        ASSERT_EQ(a.velocity(i).x, b.velocity(i).x) << i;
        ASSERT_EQ(a.spin(i), b.spin(i)) << i;
        ASSERT_EQ(a.net_force(i).x, b.net_force(i).x) << i;
    }
    EXPECT_EQ(a.contact_stress().s21, b.contact_stress().s21);
    EXPECT_EQ(a.cell().l2(), b.cell().l2());
}
}  // namespace

TEST(Determinism, ResultsDoNotDependOnTheThreadCount) {
    // 600 disks: three force-loop blocks, so threads really split the work. A fast shear makes
    // the run cross several neighbour-list rebuilds (spatial re-sorts).
    auto one = demlab::test::small_assembly(600, 5, 1);
    demlab::test::shear_at_constant_sigma22(one, 1e-2);
    const auto start = one.save_state();
    const auto rebuilds0 = one.neighbour_rebuilds();
    one.run(3000);
    for (int threads : {2, 3}) {
        auto many = Simulation::restore_state(start, threads);
        many.run(3000);
        expect_same_state(one, many);
    }
    EXPECT_GT(one.neighbour_rebuilds() - rebuilds0, 2);
}

// A packing's compaction runs frictionless, on the kernel that leaves the tangential spring out
// (and the accumulation of torques with it): the threads must agree on it as well, and no disk
// turns. The spins start at zero, so any torque left over would turn a disk.
TEST(Determinism, AFrictionlessRunIsThreadIndependentAndTurnsNoDisk) {
    auto one = demlab::test::small_assembly(600, 5, 1);
    ContactLaw law = one.contact_law();
    law.friction = 0.0;
    one.set_contact_law(law);
    demlab::test::shear_at_constant_sigma22(one, 1e-2);
    one.zero_velocities();
    const auto start = one.save_state();
    std::vector<double> theta0(one.size());
    for (std::size_t i = 0; i < one.size(); ++i) theta0[one.ids()[i]] = one.rotation(i);
    one.run(2000);
    auto two = Simulation::restore_state(start, 2);
    two.run(2000);
    expect_same_state(one, two);
    double moved = 0.0;
    for (std::size_t i = 0; i < one.size(); ++i) {
        ASSERT_EQ(one.spin(i), 0.0) << i;
        ASSERT_EQ(one.rotation(i), theta0[one.ids()[i]]) << i;  // rebuilds re-sort the disks
        moved = std::max(moved, std::abs(one.velocity(i).x));
    }
    EXPECT_GT(moved, 0.0);  // the disks do move
    EXPECT_GT(one.contact_stats().contacts, 500);
}

TEST(Determinism, SmallCellAcrossTheSeamIsThreadIndependent) {
    // 64 disks: the cell is a few diameters wide, so most rows hold pairs across the periodic
    // seams, reaching both earlier and later rows: the ordering that the one-thread scatter and
    // the several-thread gather must agree on.
    auto one = demlab::test::small_assembly(64, 3, 1);
    demlab::test::shear_at_constant_sigma22(one, 1e-2);
    const auto start = one.save_state();
    one.run(2000);
    auto two = Simulation::restore_state(start, 2);
    two.run(2000);
    expect_same_state(one, two);
}

TEST(Checkpoint, RunningTwoNEqualsNThenSaveRestoreN) {
    auto a = demlab::test::small_assembly();
    demlab::test::shear_at_constant_sigma22(a, 1e-3);
    auto b = Simulation::restore_state(a.save_state());
    a.run(3000);
    b.run(1500);
    const auto mid = b.save_state();
    auto c = Simulation::restore_state(mid);
    c.run(1500);
    EXPECT_EQ(a.save_state(), c.save_state());
    EXPECT_NE(mid, c.save_state());
}

TEST(Checkpoint, SavedBySeveralThreadsRestoresIntoOneToTheBit) {
    // Several threads keep gather slots after the per-particle forces; the checkpoint leaves them
    // out, so that it is the one-thread checkpoint whatever the thread count that wrote it.
    auto one = demlab::test::small_assembly(600, 5, 1);
    demlab::test::shear_at_constant_sigma22(one, 1e-2);
    auto two = Simulation::restore_state(one.save_state(), 2);
    one.run(1000);
    two.run(1000);
    auto back = Simulation::restore_state(two.save_state(), 1);
    EXPECT_EQ(back.save_state(), one.save_state());
    one.run(500);
    back.run(500);
    expect_same_state(one, back);
}

TEST(Checkpoint, RejectsForeignOrTruncatedBytes) {
    auto a = demlab::test::small_assembly();
    auto bytes = a.save_state();
    bytes.resize(bytes.size() / 2);
    EXPECT_THROW(Simulation::restore_state(bytes), std::runtime_error);
    std::vector<std::byte> junk(64, std::byte{7});
    EXPECT_THROW(Simulation::restore_state(junk), std::runtime_error);
}

// A rebuild files the contact history by particle id, so the ids must be 0 .. n-1, each once.
TEST(Checkpoint, RejectsParticleIdsThatAreNotAPermutation) {
    auto a = demlab::test::small_assembly();
    auto bytes = a.save_state();
    const auto ids = a.ids();
    ASSERT_GE(ids.size(), 2u);
    const auto* first = reinterpret_cast<const std::byte*>(ids.data());
    const auto at = std::search(bytes.begin(), bytes.end(), first, first + ids.size_bytes());
    ASSERT_NE(at, bytes.end());
    EXPECT_NO_THROW(Simulation::restore_state(bytes));
    std::copy(at, at + sizeof(std::int32_t), at + sizeof(std::int32_t));  // a duplicate id
    EXPECT_THROW(Simulation::restore_state(bytes), std::runtime_error);
}

// Golden regression: a fixed, seeded 100-disk packing sheared for 2000 steps. The expected
// numbers live in tests/golden/shear_100.json; DEMLAB_REGENERATE_GOLDEN=1 rewrites it.
TEST(Golden, SeededPackingReproducesStoredForcesAndStress) {
    Simulation sim = demlab::test::jittered_lattice_100();
    demlab::test::shear_at_constant_sigma22(sim, 1e-3);
    sim.run(2000);
    nlohmann::json got;
    got["sigma"] = {sim.contact_stress().s11, sim.contact_stress().s12, sim.contact_stress().s21,
                    sim.contact_stress().s22};
    got["l2"] = sim.cell().l2();
    std::vector<std::array<double, 3>> f(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        const Vec2 u = sim.displacement(i);
        f[sim.ids()[i]] = {sim.net_force(i).x, u.x, u.y};
    }
    got["particles"] = f;
    const auto golden = demlab::test::golden_file("shear_100.json", got);
    if (golden.regenerated) GTEST_SKIP() << "regenerated " << golden.path;
    ASSERT_TRUE(golden.stored) << "missing " << golden.path
                               << " (run with DEMLAB_REGENERATE_GOLDEN=1)";
    const nlohmann::json& want = *golden.stored;
    for (int k = 0; k < 4; ++k)
        EXPECT_NEAR(got["sigma"][k].get<double>(), want["sigma"][k].get<double>(), 1e-10);
    EXPECT_NEAR(got["l2"].get<double>(), want["l2"].get<double>(), 1e-12);
    ASSERT_EQ(got["particles"].size(), want["particles"].size());
    for (std::size_t i = 0; i < f.size(); ++i)
        for (int k = 0; k < 3; ++k)
            EXPECT_NEAR(got["particles"][i][k].get<double>(), want["particles"][i][k].get<double>(),
                        1e-9)
                << "particle " << i << " component " << k;
}
