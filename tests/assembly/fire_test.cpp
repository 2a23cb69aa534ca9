// FIRE relaxation (assembly/fire.hpp) and the generator that uses it: a relaxation that reaches
// the analytic rest state, leaves the simulation as it found it, and makes the same kind of packing
// as local damping in a fraction of the steps.
#include "assembly/fire.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "assembly/generator.hpp"
#include "support/test_assembly.hpp"

namespace demlab::assembly {
namespace {

dem::Simulation overlapping_pair(double overlap) {
    const dem::Disk disks[] = {{10.0, 10.0, 0.5}, {11.0 - overlap, 10.0, 0.5}};
    const dem::ContactLaw law{1000.0, 1000.0, 0.0, 0.0, false};
    dem::Numerics num;
    num.dt = 0.1 * std::sqrt(M_PI * 0.25 / 1000.0);
    num.local_damping = 0.3;
    dem::Simulation sim(disks, dem::Cell(20.0, 20.0), law, num);
    sim.control().mode11 = dem::AxisMode::fixed;
    sim.control().mode22 = dem::AxisMode::fixed;
    sim.control().shear_mode = dem::AxisMode::fixed;
    return sim;
}

double gap(const dem::Simulation& sim) {
    return std::abs(sim.position(1).x - sim.position(0).x) - sim.radius(0) - sim.radius(1);
}

// Two frictionless disks pushed into each other and let go. Undamped, they part at the speed the
// spring's energy gives them and fly on; FIRE stops them as the power turns to zero, which is
// where they just touch: at rest, no force, within one step's travel of contact.
TEST(Fire, AnOverlappingPairComesToRestJustTouching) {
    {
        dem::Simulation free_pair = overlapping_pair(0.01);
        free_pair.set_local_damping(0.0);
        free_pair.run(2000);
        EXPECT_GT(gap(free_pair), 0.05) << "without FIRE the pair flies apart";
    }
    dem::Simulation sim = overlapping_pair(0.01);
    {
        FireScope fire(sim);
        sim.run(2000);
    }
    // Within one longest step's travel at the undamped parting speed, delta sqrt(2 k / m).
    const double parting_speed = 0.01 * std::sqrt(2.0 * 1000.0 / sim.mass(0));
    EXPECT_GE(gap(sim), 0.0);
    EXPECT_LT(gap(sim), parting_speed * 4.0 * sim.dt());
    EXPECT_EQ(sim.net_force(0).x, 0.0);
    EXPECT_LT(sim.kinetic_energy(), 1e-12);
}

TEST(Fire, TheScopeRestoresTheStepAndTheDampingAndRefusesASecondHook) {
    dem::Simulation sim = overlapping_pair(0.01);
    const double dt = sim.dt();
    {
        FireScope fire(sim);
        EXPECT_EQ(sim.numerics().local_damping, 0.0);
        EXPECT_TRUE(sim.has_pre_integration_hook());
        EXPECT_THROW(FireScope second(sim), std::logic_error);
        double longest = 0.0;  // the step grows while the pair is pushed apart
        for (int k = 0; k < 50; ++k, sim.step()) longest = std::max(longest, sim.dt());
        EXPECT_GT(longest, 1.2 * dt);
    }
    EXPECT_EQ(sim.dt(), dt);
    EXPECT_EQ(sim.numerics().local_damping, 0.3);
    EXPECT_FALSE(sim.has_pre_integration_hook());
}

// The two relaxations of the generator on one seed: both meet the packing's state, and FIRE takes
// a fraction of the steps (bench/results/assembly_relaxation_2026-12-24.txt).
TEST(Generator, FireMakesTheSamePackingStateInAFractionOfTheSteps) {
    auto params = test::small_params(300, 5);
    const AssemblyStats damped = generate(params).stats;
    params.relaxation = Relaxation::fire;
    const AssemblyStats fire = generate(params).stats;
    for (const AssemblyStats* s : {&fire, &damped}) {
        EXPECT_NEAR(s->void_ratio, params.target_void_ratio, params.void_ratio_tolerance);
        EXPECT_NEAR(s->sigma11, -1.0, 1e-3);
        EXPECT_NEAR(s->sigma22, -1.0, 1e-3);
        EXPECT_LT(s->unbalanced_force_ratio, params.max_unbalanced);
        EXPECT_NEAR(s->mean_overlap, params.indentation, 0.02 * params.indentation);
        EXPECT_GT(s->coordination_no_rattlers, 3.9);
        EXPECT_LT(s->coordination_no_rattlers, 4.4);
    }
    EXPECT_LT(fire.steps * 3, damped.steps) << fire.steps << " against " << damped.steps;
}

}  // namespace
}  // namespace demlab::assembly
