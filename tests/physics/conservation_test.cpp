// Energy and momentum balance of the integrator without damping.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "assembly/random.hpp"
#include "dem/simulation.hpp"

using namespace demlab::dem;

namespace {
// A dense, agitated frictionless gas: disks on a jittered lattice with random velocities.
Simulation agitated_gas(double dt_fraction, double friction, std::uint64_t seed = 3,
                        double r_lo = 0.4, double r_hi = 0.5, double v_scale = 0.3) {
    demlab::assembly::Random rng(seed);
    std::vector<Disk> disks;
    const int nx = 12, ny = 16;
    for (int j = 0; j < ny; ++j)
        for (int i = 0; i < nx; ++i)
            disks.push_back({1.05 * i + rng.uniform(-0.02, 0.02),
                             1.05 * j + rng.uniform(-0.02, 0.02), rng.uniform(r_lo, r_hi)});
    ContactLaw law{1000.0, 1000.0, friction, 0.0, false};
    Numerics num;
    const double m_min = M_PI * r_lo * r_lo;
    num.dt = dt_fraction * std::sqrt(m_min / law.kn);
    num.local_damping = 0.0;
    Simulation sim(disks, Cell(1.05 * nx, 1.05 * ny), law, num);
    sim.control().mode11 = AxisMode::fixed;
    sim.control().mode22 = AxisMode::fixed;
    double px = 0, py = 0, m = 0;
    std::vector<Vec2> v(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) {
        v[i] = {rng.uniform(-v_scale, v_scale), rng.uniform(-v_scale, v_scale)};
        px += sim.mass(i) * v[i].x;
        py += sim.mass(i) * v[i].y;
        m += sim.mass(i);
    }
    for (std::size_t i = 0; i < sim.size(); ++i)
        sim.set_velocity(i, {v[i].x - px / m, v[i].y - py / m}, rng.uniform(-v_scale, v_scale));
    return sim;
}

// E_n = PE(x_n) + (KE(v_{n-1/2}) + KE(v_{n+1/2})) / 2; advances the simulation one step.
double energy_and_step(Simulation& sim) {
    const double pe = sim.elastic_energy();
    const double ke_before = sim.kinetic_energy();
    sim.step();
    return pe + 0.5 * (ke_before + sim.kinetic_energy());
}

// A compressed lattice whose contacts never open: smooth dynamics, so the leap-frog error is
// exactly second order (contact making/breaking adds noise to the order estimate).
double max_energy_error(double dt_fraction, double horizon) {
    Simulation sim = agitated_gas(dt_fraction, 0.0, 3, 0.54, 0.56, 0.005);
    const double e0 = energy_and_step(sim);
    double worst = 0.0;
    while (sim.time() < horizon) worst = std::max(worst, std::abs(energy_and_step(sim) - e0) / e0);
    return worst;
}
}  // namespace

TEST(Energy, ConservedWithoutDampingOrFrictionOverLongRuns) {
    Simulation sim = agitated_gas(0.05, 0.0);
    const double e0 = energy_and_step(sim);
    double worst = 0.0, last = 0.0;
    for (int block = 0; block < 1000; ++block) {
        sim.run(99);
        last = energy_and_step(sim);
        worst = std::max(worst, std::abs(last - e0) / e0);
    }
    EXPECT_GT(sim.contact_stats().contacts, 0);
    EXPECT_GT(sim.steps(), 99'000);
    // Bounded error, no drift over 1e5 steps (symplectic leap-frog).
    EXPECT_LT(worst, 2e-3);
    EXPECT_LT(std::abs(last - e0) / e0, 2e-3);
}

TEST(Energy, ErrorFallsAsDtSquared) {
    const double horizon = 40.0 * std::sqrt(M_PI * 0.3 / 1000.0);  // ~40 contact times
    const double coarse = max_energy_error(0.1, horizon);
    const double fine = max_energy_error(0.05, horizon);
    ASSERT_GT(fine, 0.0);
    const double order = std::log2(coarse / fine);
    EXPECT_GT(order, 1.6) << "coarse " << coarse << " fine " << fine;
    EXPECT_LT(order, 2.4) << "coarse " << coarse << " fine " << fine;
}

TEST(Momentum, ConservedToRoundOffWithFrictionAndWithoutDamping) {
    Simulation sim = agitated_gas(0.1, 0.5);
    sim.run(20000);
    double px = 0, py = 0, scale = 0;
    for (std::size_t i = 0; i < sim.size(); ++i) {
        px += sim.mass(i) * sim.velocity(i).x;
        py += sim.mass(i) * sim.velocity(i).y;
        scale += sim.mass(i) * std::hypot(sim.velocity(i).x, sim.velocity(i).y);
    }
    EXPECT_GT(sim.contact_stats().contacts, 0);
    EXPECT_LT(std::hypot(px, py), 1e-12 * scale);
}
