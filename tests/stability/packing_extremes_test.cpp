// Packings at the edges: the widest size ratio the schema allows, a target stress near zero
// (a packing near jamming), and a loose packing.
#include <gtest/gtest.h>

#include "tiny_packing.hpp"

using namespace demlab;

TEST(StabilityPacking, TargetStressNearZeroIsHeldByTheServo) {
    // The packing was made at p0: the servo first unloads it by three orders of magnitude.
    auto s = test::tiny_spec("I");
    s["loading"]["sigma22"] = -1e-3;
    s["loading"]["gamma_max"] = 0.005;
    s["loading"]["rate"] = {{"inertial_number", 1e-3}};  // gamma_dot = I sqrt(|sigma22|)
    s["outputs"] = {{"timeseries_interval", 5e-5}, {"profile_interval", 0.005}, {"slices", 8}};
    s["numerics"] = {{"servo_gain", 0.5}};
    const auto run = test::run_case("sigma22_small", s);
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    lim.sigma22 = -1e-3;
    lim.sigma22_rel_tol = 0.2;
    lim.sigma22_mean_tol = 0.05;
    // Unloading releases the elastic energy stored at p0, ~1e-3 p0 D50^2 per particle (half of
    // kn delta^2 per contact, two contacts each): what moves must stay well below it.
    lim.ke_per_particle = 1e-4;
    lim.settle_fraction = 0.3;
    const auto f = test::expect_stable(run.series, lim);
    RecordProperty("mean_sigma22_rel", std::to_string(f.mean_sigma22_rel));
    // Overlaps scale with the pressure: ~1e-6 D50 here.
    EXPECT_LT(run.series.mean_overlap.back(), 1e-5);
}
