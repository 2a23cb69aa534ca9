// The Verlet list's rebuild criterion: a listed pair's gap can have closed by at most the two
// largest displacements since the rebuild (those of two different particles), so the list is
// rebuilt when their sum reaches the skin, not at twice the largest. A lone fast particle (a
// rattler kicked by the skeleton) then rebuilds half as often, and the list stays complete. And
// the rebuild itself: each contact's history follows its pair of particle ids.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <utility>
#include <vector>

#include "dem/simulation.hpp"
#include "support/test_assembly.hpp"

using namespace demlab::dem;

namespace {
constexpr double kKn = 1000.0;

// Disks of diameter 1 on a square lattice of spacing 2 (no contacts), cell fixed.
Simulation gas(int cols, int rows) {
    std::vector<Disk> disks;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i) disks.push_back({2.0 * i + 1.0, 2.0 * j + 1.0, 0.5});
    Numerics num;
    num.dt = 0.05 * std::sqrt(M_PI * 0.25 / kKn);
    Simulation sim(disks, Cell(2.0 * cols, 2.0 * rows), ContactLaw{kKn, kKn, 0.5, 0.0, false}, num);
    sim.control().mode11 = AxisMode::fixed;
    sim.control().mode22 = AxisMode::fixed;
    return sim;
}

std::size_t index_of(const Simulation& sim, int id) {
    for (std::size_t i = 0; i < sim.size(); ++i)
        if (sim.ids()[i] == id) return i;
    return sim.size();
}
}  // namespace

TEST(NeighbourList, ALoneMovingDiskRebuildsOnlyWhenItHasCrossedTheWholeSkin) {
    Simulation sim = gas(4, 4);
    const double v = 0.01, skin = sim.numerics().skin;
    sim.set_velocity(index_of(sim, 5), {v, 0.0}, 0.0);
    const auto start = sim.neighbour_rebuilds();
    const auto steps_to = [&](double distance) {
        return static_cast<std::int64_t>(distance / (v * sim.dt()));
    };
    sim.run(steps_to(0.9 * skin));  // twice the largest displacement passed the skin long ago
    EXPECT_EQ(sim.neighbour_rebuilds(), start);
    sim.run(steps_to(0.2 * skin));
    EXPECT_EQ(sim.neighbour_rebuilds(), start + 1);
}

TEST(NeighbourList, TwoDisksClosingAnUnlistedGapStillCollide) {
    // The gap (1.5 skins) is not in the list at the start; both disks move, so the sum of the
    // two displacements reaches the skin when the gap has closed by one skin, and the rebuild
    // lists the pair before it touches. The collision then reverses both velocities.
    const double skin = Numerics{}.skin, gap = 1.5 * skin;
    const Disk disks[2] = {{5.0, 10.0, 0.5}, {6.0 + gap, 10.0, 0.5}};
    Numerics num;
    num.dt = 0.05 * std::sqrt(M_PI * 0.25 / kKn);
    Simulation sim(disks, Cell(20.0, 20.0), ContactLaw{kKn, kKn, 0.5, 0.0, false}, num);
    sim.control().mode11 = AxisMode::fixed;
    sim.control().mode22 = AxisMode::fixed;
    const std::size_t a = index_of(sim, 0);
    const double v = 0.01;
    sim.set_velocity(a, {v, 0.0}, 0.0);
    sim.set_velocity(1 - a, {-v, 0.0}, 0.0);
    ASSERT_EQ(sim.neighbour_pairs(), 0u);
    double closest = 1e300;
    // Closing takes gap / (2 v) = 7.5 time units (5,300 steps), the contact ~0.05 (35 steps).
    for (int k = 0; k < 8000; ++k) {
        sim.step();
        const Vec2 xa = sim.position(index_of(sim, 0)), xb = sim.position(index_of(sim, 1));
        closest = std::min(closest, std::hypot(xb.x - xa.x, xb.y - xa.y));
    }
    EXPECT_LT(sim.velocity(index_of(sim, 0)).x, -0.9 * v);  // bounced (elastic, undamped)
    EXPECT_GT(sim.velocity(index_of(sim, 1)).x, 0.9 * v);
    EXPECT_LT(closest, 1.0);  // they did touch: the contact was found, not missed
    EXPECT_GT(closest, 0.95);
}

// A rebuild re-sorts the particles and lists the pairs anew; each contact's tangential force must
// follow its pair of particle ids, whichever particle now owns the row. A twin with a wider skin
// rebuilds at other steps (and sums in another order, so the two drift apart by round-off only):
// right after each rebuild of the first, every contact must carry the twin's tangential force. A
// lost or misfiled history would restart it from zero or give it another pair's value, an error
// of the order of the forces themselves (they change by up to half the largest in one step here).
TEST(NeighbourList, ARebuildCarriesEachContactsTangentialForceToTheSamePair) {
    Simulation sim = demlab::test::jittered_lattice_100();
    Simulation twin = demlab::test::jittered_lattice_100(2.5);
    for (Simulation* s : {&sim, &twin}) demlab::test::shear_at_constant_sigma22(*s, 1e-3);
    using Key = std::pair<std::int32_t, std::int32_t>;
    auto tangential = [](const Simulation& s) {
        std::map<Key, double> ft;
        for (const auto& c : s.contact_forces())
            ft[{std::min(c.id_i, c.id_j), std::max(c.id_i, c.id_j)}] = c.ft;
        return ft;
    };
    int rebuilds_checked = 0, pairs_checked = 0;
    for (int step = 0; step < 800; ++step) {  // then round-off chaos nears 1e-6
        const auto rebuilds = sim.neighbour_rebuilds(), twin_rebuilds = twin.neighbour_rebuilds();
        sim.step();
        twin.step();
        if (sim.neighbour_rebuilds() == rebuilds || twin.neighbour_rebuilds() != twin_rebuilds)
            continue;
        ++rebuilds_checked;
        const auto want = tangential(twin);
        double largest = 0.0;
        for (const auto& [key, ft] : want) largest = std::max(largest, std::abs(ft));
        for (const auto& [key, ft] : tangential(sim)) {
            const auto it = want.find(key);
            ASSERT_NE(it, want.end()) << "pair " << key.first << "-" << key.second;
            EXPECT_NEAR(ft, it->second, 1e-6 * largest)
                << "pair " << key.first << "-" << key.second << " at step " << step;
            if (std::abs(ft) > 0.1 * largest) ++pairs_checked;
        }
    }
    EXPECT_GE(rebuilds_checked, 3);
    EXPECT_GT(pairs_checked, 100);  // not vacuous: loaded contacts crossed the rebuilds
}
