// The identities of the paper's §2.6 for the constrained tests, on a transformed copy of one
// packing driven by the real body-force controller and measured by the real slice profiles:
//
//  rotation by 180° (x -> -x):  the stress tensor is unchanged, gamma and gamma'' keep their values
//     at corresponding heights and gamma' changes sign:  sigma21(g, g', g'') = sigma21(g, -g',
//     g''). The target -U1(-x2) = A x2 - B cos(k x2 + phi) is the same profile with phi -> pi -
//     phi.
//  mirror x1 -> -x1:  every measure and sigma21 change sign (shear -A, phase phi + pi):
//     sigma21(g, g', g'') = -sigma21(-g, -g', -g''); with the rotation this gives the paper's
//     sigma21(g, g', g'') = -sigma21(-g, g', -g'').
//
// Granular dynamics amplifies round-off (the two copies sum forces in different orders), so the
// identities are checked to round-off over a short horizon.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <tuple>
#include <vector>

#include "measure/profiles.hpp"
#include "protocol/body_force_controller.hpp"
#include "support/test_assembly.hpp"

using namespace demlab;
using dem::Vec2;

namespace {
constexpr int kSlices = 16;
constexpr int kWave = 2;
constexpr double kPhi = 0.7;         // no symmetry of its own
constexpr double kShearRate = 2e-3;  // fast enough that 100 steps carry a signal
constexpr double kBRate = 0.05;      // D50 per time: drives the sinusoid from rest

enum class Transform { none, rotate180, mirror_x1 };

struct Scene {
    std::vector<dem::Disk> disks;  // by particle id
    dem::Cell cell;
    dem::Numerics numerics;  // the packing's time step
    dem::ContactLaw law;     // its stiffness (the overlaps were made with it), friction 0.5
};

Scene base_scene() {
    const dem::Simulation packed = test::small_assembly(400, 7);
    dem::ContactLaw law = packed.contact_law();
    law.friction = 0.5;
    Scene s{std::vector<dem::Disk>(packed.size()), packed.cell(), packed.numerics(), law};
    for (std::size_t i = 0; i < packed.size(); ++i) {
        const Vec2 x = packed.position(i);
        s.disks[static_cast<std::size_t>(packed.ids()[i])] = {x.x, x.y, packed.radius(i)};
    }
    return s;
}

Scene transformed(const Scene& base, Transform t) {
    Scene s = base;
    if (t == Transform::rotate180) {
        for (auto& d : s.disks) d = {-d.x, -d.y, d.r};  // the lattice maps onto itself: same cell
    } else if (t == Transform::mirror_x1) {
        for (auto& d : s.disks) d.x = -d.x;
        s.cell = dem::Cell(base.cell.l1(), base.cell.l2(), -base.cell.shear());
    }
    return s;
}

// One constrained run: cell sheared at the rate, sigma22 servo, controller driving B = kBRate t.
struct Run {
    dem::Simulation sim;
    protocol::BodyForceController controller;

    Run(const Scene& s, Transform t)
        : sim(s.disks, s.cell, s.law, s.numerics),
          controller(protocol::ControllerParams{}, std::sqrt(M_PI * 0.25 / s.law.kn), 1.0,
                     s.cell.l2(), kShearRate) {
        sim.set_reference();
        double rate = kShearRate, phi = kPhi;
        if (t == Transform::rotate180) phi = M_PI - kPhi;
        if (t == Transform::mirror_x1) {
            rate = -kShearRate;
            phi = kPhi + M_PI;
        }
        test::shear_at_constant_sigma22(sim, rate);
        controller.set_profile(kWave, phi);
        sim.set_pre_integration_hook(
            [this](dem::Simulation& m) { controller.apply(m, kBRate * m.time(), kBRate); });
    }
    std::map<int, double> body_force_by_id() const {
        std::map<int, double> b;
        for (std::size_t i = 0; i < sim.size(); ++i) b[sim.ids()[i]] = sim.body_force_x()[i];
        return b;
    }
};

// The slice of the transformed copy that corresponds to slice j of the original, and the slice
// boundary (index of the slice above it) that corresponds to boundary i.
int image_slice(Transform t, int j) { return t == Transform::rotate180 ? kSlices - 1 - j : j; }
int image_boundary(Transform t, int i) {
    return t == Transform::rotate180 ? (kSlices - i) % kSlices : i;
}

void expect_identities(Transform t, double sigma_sign) {
    const Scene base = base_scene();
    Run a(base, Transform::none), b(transformed(base, t), t);
    double largest_body_force = 0.0, profile_range = 0.0;
    for (int block = 0; block < 10; ++block) {
        a.sim.run(10);
        b.sim.run(10);
        const auto sa = a.sim.contact_stress(), sb = b.sim.contact_stress();
        ASSERT_NEAR(sa.s21, sigma_sign * sb.s21, 1e-9) << "after " << a.sim.steps() << " steps";
        ASSERT_NEAR(sa.s22, sb.s22, 1e-9);
        ASSERT_NEAR(sa.s11, sb.s11, 1e-9);

        const auto pa = measure::measure_slices(a.sim, kSlices),
                   pb = measure::measure_slices(b.sim, kSlices);
        double lo = 1e300, hi = -1e300;
        for (int j = 0; j < kSlices; ++j) {
            const int k = image_slice(t, j);
            EXPECT_NEAR(pa.sigma21_strip[j], sigma_sign * pb.sigma21_strip[k], 1e-9)
                << "slice " << j;
            EXPECT_NEAR(pa.sigma21_surface[j],
                        sigma_sign * pb.sigma21_surface[image_boundary(t, j)], 1e-9)
                << "boundary below slice " << j;
            // u1 relative to the affine field: odd under both maps, so gamma' = u1'' flips under
            // the rotation (x2 -> -x2 twice) and all three measures flip under the mirror.
            EXPECT_NEAR(pa.u1_fluct[j], -pb.u1_fluct[k], 1e-11) << "slice " << j;
            lo = std::min(lo, pa.sigma21_strip[j]);
            hi = std::max(hi, pa.sigma21_strip[j]);
        }
        profile_range = std::max(profile_range, hi - lo);
        const auto ba = a.body_force_by_id(), bb = b.body_force_by_id();
        for (const auto& [id, f] : ba) {
            EXPECT_NEAR(f, -bb.at(id), 1e-9) << "particle " << id;
            largest_body_force = std::max(largest_body_force, std::abs(f));
        }
    }
    // Not vacuous: the controller pushed the packing and the stress profile is not uniform.
    EXPECT_GT(largest_body_force, 1e-3);
    EXPECT_GT(profile_range, 1e-2);
    EXPECT_GT(std::abs(a.sim.contact_stress().s21), 1e-3);
}
}  // namespace

TEST(Objectivity, RotatingThePackingBy180DegreesKeepsSigma21AndFlipsGammaPrime) {
    expect_identities(Transform::rotate180, +1.0);
}

TEST(Objectivity, MirroringX1FlipsSigma21AndEveryMeasure) {
    expect_identities(Transform::mirror_x1, -1.0);
}

// The node-scale tracking error the recorder writes (`tracking_error_nodes`) is the worst deviation
// of the nodes' hat-weighted mean u1 (relative to the packing's mean) from the hat mean of the
// target, recomputed here from the particle field with the nodes at (j + 1/2) / M.
TEST(BodyForceTracking, NodeErrorIsTheWorstHatMeanDeviationFromTheTarget) {
    ::Run a(base_scene(), Transform::none);
    a.sim.run(100);
    const double B = kBRate * a.sim.time();
    const std::size_t n = a.sim.size();
    std::vector<double> s2(n), u1(n), v1(n);
    a.sim.horizontal_fluctuations(s2, u1, v1);
    const int m = a.controller.nodes();
    std::vector<double> mass(m), moment(m);
    double total = 0.0, mean = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        const double mi = a.sim.mass(i);
        total += mi;
        mean += mi * u1[i];
        for (int j = 0; j < m; ++j) {  // hat of half-width 1/M around each node, periodic
            const double d = std::remainder(s2[i] - (j + 0.5) / m, 1.0) * m;
            const double w = std::max(0.0, 1.0 - std::abs(d));
            mass[j] += w * mi;
            moment[j] += w * mi * u1[i];
        }
    }
    mean /= total;
    const double sinc = std::sin(M_PI * kWave / m) / (M_PI * kWave / m);
    double worst = 0.0;
    for (int j = 0; j < m; ++j) {
        const double target = B * sinc * sinc * std::cos(2 * M_PI * kWave * (j + 0.5) / m - kPhi);
        worst = std::max(worst, std::abs(target - (moment[j] / mass[j] - mean)));
    }
    EXPECT_GT(worst, 1e-4 * B);  // a driven profile: not trivially zero
    EXPECT_NEAR(a.controller.node_tracking_error(a.sim, B), worst, 1e-12 * B);
}

// The slice-scale tracking error of every time-series row reads the light pass; the payload's
// profiles read measure_slices. Both must see the same slice means, to the bit.
TEST(BodyForceTracking, TheLightSlicePassGivesMeasureSlicesDisplacementsToTheBit) {
    ::Run a(base_scene(), Transform::none);
    a.sim.run(100);
    const auto full = measure::measure_slices(a.sim, kSlices);
    const auto light = measure::measure_slice_fluctuations(a.sim, kSlices);
    ASSERT_EQ(light.slices, full.slices);
    EXPECT_EQ(light.l2, full.l2);
    EXPECT_EQ(light.centre, full.centre);
    EXPECT_EQ(light.count, full.count);
    EXPECT_EQ(light.u1_fluct, full.u1_fluct);
    EXPECT_GT(*std::max_element(light.u1_fluct.begin(), light.u1_fluct.end()), 0.0);
}

// Rattlers: a particle that no contact pushed in the last step gets no body force (a pushed one
// took the command's noise as a random walk in velocity across its cage), the others keep theirs,
// and the forces still sum to zero. The contacts are read independently, from the contact list.
TEST(BodyForceConstraint, OnlyParticlesInContactArePushedAndTheForcesSumToZero) {
    ::Run a(base_scene(), Transform::none);
    a.sim.run(100);
    std::vector<bool> in_contact(a.sim.size(), false);
    std::map<int, std::size_t> index_of;
    for (std::size_t i = 0; i < a.sim.size(); ++i) index_of[a.sim.ids()[i]] = i;
    for (const auto& c : a.sim.contact_forces()) {
        in_contact[index_of.at(c.id_i)] = true;
        in_contact[index_of.at(c.id_j)] = true;
    }
    a.controller.apply(a.sim, kBRate * a.sim.time(), kBRate);
    const auto bx = a.sim.body_force_x();
    int rattlers = 0;
    double net = 0.0, largest = 0.0;
    for (std::size_t i = 0; i < a.sim.size(); ++i) {
        EXPECT_EQ(a.sim.touching()[i], in_contact[i] ? 1.0 : 0.0) << "particle " << i;
        if (!in_contact[i]) {
            ++rattlers;
            EXPECT_EQ(bx[i], 0.0) << "rattler " << i;
        } else {
            EXPECT_NE(bx[i], 0.0) << "particle " << i;
        }
        net += bx[i];
        largest = std::max(largest, std::abs(bx[i]));
    }
    EXPECT_GT(rattlers, 0);  // not vacuous: this packing has rattlers
    EXPECT_GT(largest, 1e-4);
    EXPECT_NEAR(net, 0.0, 1e-12 * largest * static_cast<double>(a.sim.size()));
    EXPECT_NEAR(a.controller.net_force(), net, 1e-15 * static_cast<double>(a.sim.size()));
}

// The controller sums over the force loop's particle blocks on its threads and adds the blocks'
// sums in block order, so a constrained run has the same bits for any thread count. 600 disks
// make three blocks, so the threads really split the sums; the shear crosses rebuilds (re-sorts).
TEST(BodyForceConstraint, ResultsDoNotDependOnTheThreadCount) {
    const auto start = test::small_assembly(600, 5).save_state();
    auto constrained_run = [&](int threads) {
        auto sim = dem::Simulation::restore_state(start, threads);
        protocol::BodyForceController controller(protocol::ControllerParams{},
                                                 std::sqrt(M_PI * 0.25 / sim.contact_law().kn), 1.0,
                                                 sim.cell().l2(), kShearRate);
        sim.set_reference();
        test::shear_at_constant_sigma22(sim, kShearRate);
        controller.set_profile(3, kPhi);
        sim.set_pre_integration_hook(
            [&](dem::Simulation& m) { controller.apply(m, kBRate * m.time(), kBRate); });
        sim.run(1500);
        std::map<int, std::pair<double, double>> by_id;  // body force, x1 position
        for (std::size_t i = 0; i < sim.size(); ++i)
            by_id[sim.ids()[i]] = {sim.body_force_x()[i], sim.unwrapped_position(i).x};
        return std::tuple{by_id, controller.max_node_error(), sim.neighbour_rebuilds()};
    };
    const auto [one, error_one, rebuilds] = constrained_run(1);
    ASSERT_GT(test::small_assembly(600, 5).particle_blocks(), 2u);
    EXPECT_GT(rebuilds, 1);
    for (int threads : {2, 3}) {
        const auto [many, error_many, rebuilds_many] = constrained_run(threads);
        EXPECT_EQ(error_many, error_one) << threads << " threads";
        for (const auto& [id, value] : one) {
            ASSERT_EQ(many.at(id).first, value.first) << "body force, particle " << id;
            ASSERT_EQ(many.at(id).second, value.second) << "position, particle " << id;
        }
    }
}

// The projection law relaxes a node's displacement error over tracking_strain of strain, but
// never over more than tracking_time inertial times: below I = 1e-4 / 3 the bound holds the time
// (a packing creeps away from the profile at a rate of its own; with the time unbounded Series
// III's wave fell 0.006 and then 0.013 p0 per step of rate, docs/physics.md). At the default rate
// the bound does not bind, to the bit.
TEST(BodyForceConstraint, TheRelaxationTimeIsBoundedInInertialTimes) {
    const protocol::ControllerParams params;  // tracking_strain 1e-4, tracking_time 3
    ASSERT_EQ(params.tracking_strain, 1e-4);
    ASSERT_EQ(params.tracking_time, 3.0);
    const double p0 = 1.0, inertial_time = 1.0 / std::sqrt(p0), l2 = 40.0, t_c = 0.04;
    auto relaxation_at = [&](double inertial_number, protocol::ControllerParams p) {
        return protocol::BodyForceController(p, t_c, inertial_time, l2,
                                             inertial_number * std::sqrt(p0))
            .relaxation_time();
    };
    EXPECT_EQ(relaxation_at(1e-3, params), 1e-4 / (1e-3 * std::sqrt(p0)));  // over the strain
    EXPECT_EQ(relaxation_at(1e-4, params), 1e-4 / (1e-4 * std::sqrt(p0)));  // the default's
    EXPECT_DOUBLE_EQ(relaxation_at(1e-5, params), 3.0 * inertial_time);     // bounded
    EXPECT_DOUBLE_EQ(relaxation_at(1e-7, params), 3.0 * inertial_time);
    protocol::ControllerParams tight = params;
    tight.tracking_time = 0.5;  // binds at the default rate too
    EXPECT_DOUBLE_EQ(relaxation_at(1e-4, tight), 0.5 * inertial_time);
    tight.tracking_time = 0.0;
    EXPECT_THROW(relaxation_at(1e-4, tight), std::invalid_argument);
}
