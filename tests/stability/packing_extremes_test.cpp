// Packings at the edges: the widest size ratio the schema allows, a target stress near zero
// (a packing near jamming), and a void ratio the compactions miss.
#include <gtest/gtest.h>

#include <chrono>

#include "assembly/generator.hpp"
#include "run/assembly_source.hpp"
#include "spec/experiment_spec.hpp"
#include "support/test_assembly.hpp"
#include "tiny_packing.hpp"

using namespace demlab;

TEST(StabilityPacking, TargetStressNearZeroIsHeldByTheServo) {
    // The packing was made at p0: the servo first unloads it by three orders of magnitude.
    auto s = test::tiny_spec("I");
    s["loading"]["sigma22"] = -1e-3;
    s["loading"]["gamma_max"] = 0.005;
    s["loading"]["rate"] = {{"inertial_number", 1e-3}};  // gamma_dot = I sqrt(|sigma22|)
    s["outputs"] = {{"timeseries_interval", 5e-5}, {"profile_interval", 0.005}, {"slices", 8}};
    // A servo ten times faster than the default (time constant 0.2 contact times) needs the
    // finer step: at the default fraction 0.3 it would exceed the deadbeat correction per step,
    // which validation refuses (numerics.servo_gain <= 0.1 / time_step_fraction).
    s["numerics"] = {{"servo_gain", 0.5}, {"time_step_fraction", 0.1}};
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
    test::expect_stable(run.series, lim);
    // Overlaps scale with the pressure: ~1e-6 D50 here.
    EXPECT_LT(run.series.mean_overlap.back(), 1e-5);
}

// A void ratio outside what compaction reaches (frictionless 0.17-0.18, friction 0.5 about
// 0.25) is refused by the schema before any work (proto/examples/invalid/
// unreachable_void_ratio.json). Inside the range, a target the compactions still miss (here one
// asked to 1e-7, closer than placements scatter) fails after eight compactions of 64 disks
// (~3 s), naming the field.
TEST(StabilityPacking, MissedVoidRatioFailsWithTheFieldNamed) {
    const auto t0 = std::chrono::steady_clock::now();
    assembly::GenerateParams p = test::small_params(64, 1);
    p.target_void_ratio = 0.2;
    p.void_ratio_tolerance = 1e-7;
    try {
        assembly::generate(p, {});
        FAIL() << "a void ratio was hit to 1e-7";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("target_void_ratio"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("8 compactions"), std::string::npos) << e.what();
        RecordProperty("message", e.what());
    }
    RecordProperty(
        "seconds",
        std::to_string(
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()));
}

// The relaxation is part of a generated packing's identity. Local damping's key is the key of the
// packings made before the choice existed (when it was the default), so their cache files and
// the reproduction's packings stay valid; FIRE, the default since, makes other packings, which
// must not hit their cache. (GeneratedPackings pins both keys' values.)
TEST(StabilityPacking, FireRelaxationIsItsOwnPackingAndLocalDampingKeepsItsId) {
    auto spec = test::tiny_spec("I");
    spec["assembly"] = {{"generate", {{"particles", 400}}}};
    const auto id_of = [](nlohmann::json s) {
        return run::generated_assembly_id(spec::parse_experiment(test::canonical(s)));
    };
    const std::string plain = id_of(spec);
    spec["assembly"]["generate"]["relaxation"] = "fire";
    EXPECT_EQ(id_of(spec), plain);
    spec["assembly"]["generate"]["relaxation"] = "local_damping";
    EXPECT_NE(id_of(spec), plain);
}
