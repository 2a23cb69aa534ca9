// Two-disk contacts against analytic results: duration and restitution of a head-on collision,
// the tangential spring and its Coulomb cap, and objectivity under rigid rotation.
#include <gtest/gtest.h>

#include <cmath>

#include "dem/simulation.hpp"

using namespace demlab::dem;

namespace {
constexpr double kKn = 1000.0;

struct Pair {
    Simulation sim;
    std::size_t a, b;  // indices of disk 0 and disk 1 (ids)
};

Pair make_pair(double gap, ContactLaw law, double dt_fraction, double local_damping = 0.0) {
    const Disk disks[2] = {{5.0, 10.0, 0.5}, {6.0 + gap, 10.0, 0.5}};
    Numerics num;
    const double m = M_PI * 0.25;
    num.dt = dt_fraction * std::sqrt(m / std::max(law.kn, law.kt));
    num.local_damping = local_damping;
    Simulation sim(disks, Cell(20.0, 20.0), law, num);
    sim.control().mode11 = AxisMode::fixed;
    sim.control().mode22 = AxisMode::fixed;
    std::size_t a = sim.ids()[0] == 0 ? 0 : 1;
    return {std::move(sim), a, 1 - a};
}

struct Collision {
    double duration, restitution;
};

Collision collide(ContactLaw law, double v0) {
    Pair p = make_pair(0.01, law, 0.005);
    p.sim.set_velocity(p.a, {v0, 0.0}, 0.0);
    p.sim.set_velocity(p.b, {-v0, 0.0}, 0.0);
    auto overlap = [&] {
        const Vec2 xa = p.sim.position(p.a), xb = p.sim.position(p.b);
        return 1.0 - std::hypot(xb.x - xa.x, xb.y - xa.y);
    };
    while (overlap() <= 0.0) p.sim.step();
    const double t0 = p.sim.time();
    while (overlap() > 0.0) p.sim.step();
    // Resolution is one step (dt = 0.005 t_c: ~0.2% of the duration).
    const double v_rel_after = p.sim.velocity(p.b).x - p.sim.velocity(p.a).x;
    return {p.sim.time() - t0, v_rel_after / (2.0 * v0)};
}
}  // namespace

TEST(TwoDisk, UndampedCollisionLastsHalfAPeriodAndIsElastic) {
    ContactLaw law{kKn, kKn, 0.5, 0.0, false};
    const Collision c = collide(law, 0.05);
    const double meff = 0.5 * M_PI * 0.25;
    const double expected = M_PI * std::sqrt(meff / kKn);
    EXPECT_NEAR(c.duration, expected, 0.01 * expected);
    EXPECT_NEAR(c.restitution, 1.0, 2e-3);
}

TEST(TwoDisk, DashpotGivesAnalyticRestitutionAndDuration) {
    // LAMMPS conventions: the linear spring-dashpot is not clipped, so the analytic solution
    // x'' + 2 zeta w x' + w^2 x = 0 applies over the whole contact.
    const double meff = 0.5 * M_PI * 0.25;
    const double omega = std::sqrt(kKn / meff);
    const double zeta = 0.3;
    ContactLaw law{kKn, kKn, 0.5, 2.0 * zeta * omega, true};  // gamma_n = c / meff
    const Collision c = collide(law, 0.05);
    const double wd = omega * std::sqrt(1.0 - zeta * zeta);
    EXPECT_NEAR(c.duration, M_PI / wd, 0.01 * M_PI / wd);
    EXPECT_NEAR(c.restitution, std::exp(-zeta * M_PI / std::sqrt(1.0 - zeta * zeta)), 5e-3);
}

TEST(TwoDisk, TangentialSpringGrowsByKtDtVtThenSlidesAtCoulombLimit) {
    ContactLaw law{kKn, kKn, 0.5, 0.0, false};
    Pair p = make_pair(-0.002, law, 0.01);  // overlap 0.002
    const double vt = 0.01;
    p.sim.set_velocity(p.b, {0.0, vt}, 0.0);
    p.sim.step();
    auto forces = p.sim.contact_forces();
    ASSERT_EQ(forces.size(), 1u);
    const double fn = kKn * 0.002;
    // Seen from disk 0 (row particle, n from 0 to 1 = +x, t = +y): disk 1 moves +t, dragging 0.
    EXPECT_NEAR(forces[0].ft, kKn * vt * p.sim.dt(), 1e-12);
    EXPECT_GT(p.sim.net_force(p.a).y, 0.0);
    EXPECT_LT(forces[0].ft, law.friction * fn);
    // Fast enough to exceed the cap in one step: the force sits exactly at mu * fn of the overlap
    // the force was computed with (the initial one).
    Pair q = make_pair(-0.002, law, 0.01);
    q.sim.set_velocity(q.b, {0.0, 3.0 * law.friction * fn / (law.kt * q.sim.dt())}, 0.0);
    q.sim.step();
    forces = q.sim.contact_forces();
    ASSERT_EQ(forces.size(), 1u);
    EXPECT_NEAR(forces[0].ft, law.friction * fn, 1e-9 * fn);
    EXPECT_EQ(q.sim.contact_stats().sliding, 1);
}

TEST(TwoDisk, RigidRotationOfATouchingPairCreatesNoTangentialForce) {
    ContactLaw law{kKn, kKn, 0.5, 0.0, false};
    Pair p = make_pair(-0.002, law, 0.01);
    // Rigid rotation about the pair's centre at rate W: v = W x (r - c), spins W.
    const double w = 0.02;
    const Vec2 xa = p.sim.position(p.a), xb = p.sim.position(p.b);
    const double cx = 0.5 * (xa.x + xb.x), cy = 0.5 * (xa.y + xb.y);
    p.sim.set_velocity(p.a, {-w * (xa.y - cy), w * (xa.x - cx)}, w);
    p.sim.set_velocity(p.b, {-w * (xb.y - cy), w * (xb.x - cx)}, w);
    p.sim.step();
    const auto forces = p.sim.contact_forces();
    ASSERT_EQ(forces.size(), 1u);
    EXPECT_NEAR(forces[0].ft, 0.0, 1e-14 * forces[0].fn);
}

TEST(TimeStep, RefusesAStepAtOrAboveTheCriticalStep) {
    ContactLaw law{kKn, kKn, 0.5, 0.0, false};
    const double m = M_PI * 0.25;
    const double crit = law.critical_time_step(m);
    const Disk disks[2] = {{5.0, 10.0, 0.5}, {6.0, 10.0, 0.5}};
    Numerics num;
    num.dt = crit;
    EXPECT_THROW(Simulation(disks, Cell(20.0, 20.0), law, num), std::invalid_argument);
    num.dt = 0.5 * crit;
    EXPECT_NO_THROW(Simulation(disks, Cell(20.0, 20.0), law, num));
    try {
        num.dt = 2.0 * crit;
        Simulation s(disks, Cell(20.0, 20.0), law, num);
        FAIL() << "an unstable step was accepted";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("time_step_fraction"), std::string::npos);
    }
}
