// Contact laws at the ends of what the schema allows: very stiff (kn/p0 = 1e5, dt 12x smaller),
// very soft (5% mean overlap), the stiffest tangential spring at the largest time-step fraction,
// and friction 0 and 1 on the examples' packing.
#include <gtest/gtest.h>

#include "run/assembly_source.hpp"
#include "tiny_packing.hpp"

using namespace demlab;

namespace {
// A short Series I shear of a tiny packing with the given material/numerics changes.
test::CaseRun short_shear(const std::string& name, const nlohmann::json& material,
                          const nlohmann::json& numerics = nlohmann::json::object(),
                          double gamma_max = 0.02) {
    auto s = test::tiny_spec("I");
    s["material"] = material;
    if (!numerics.empty()) s["numerics"] = numerics;
    s["loading"]["gamma_max"] = gamma_max;
    s["loading"]["rate"] = {{"inertial_number", 1e-3}};
    s["outputs"] = {{"timeseries_interval", 1e-4}, {"profile_interval", 0.01}, {"slices", 8}};
    return test::run_case(name, s);
}
}  // namespace

TEST(StabilityContacts, VeryStiffContactsKeepOverlapsAtTheirScale) {
    // The servo corrects a fraction g of the stress error per step: under shear dilatancy its lag
    // is ~ g^-1 (d eps22/dt) K22 dt, which grows as sqrt(kn). At kn/p0 = 1e5 the default g = 0.05
    // leaves sigma22 ~11% below target on average (see the report of issue 7); g = 0.5 holds it,
    // with the finer step (g <= 0.1 / fraction) and the former default damping 0.1: at the
    // default damping 0.02 the mean lag was 3.5 % and the worst row 7.8 % (docs/accuracy.md).
    const auto run =
        short_shear("stiff", {{"stiffness", {{"kn_over_p0", 1e5}}}},
                    {{"servo_gain", 0.5}, {"time_step_fraction", 0.1}, {"local_damping", 0.1}},
                    0.005);  // 12x the steps per unit time of the default stiffness
    EXPECT_DOUBLE_EQ(run.result.summary["kn_over_p0"].get<double>(), 1e5);
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    lim.max_overlap = 1e-3;  // mean overlap ~ 0.82 / kn ~ 1e-5 D50
    lim.sigma22_rel_tol = 0.06;
    lim.sigma22_mean_tol = 0.03;  // a short run: the onset of dilatancy weighs in the mean
    test::expect_stable(run.series, lim);
    for (double v : run.series.mean_overlap) EXPECT_LT(v, 5e-5);
    RecordProperty("mean_overlap_final", std::to_string(run.series.mean_overlap.back()));
}

TEST(StabilityContacts, VerySoftContactsRunAtTheirIndentation) {
    const auto run = short_shear("soft", {{"stiffness", {{"indentation", 0.05}}}});
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    lim.max_overlap = 0.5;  // 5% mean: the largest ones are several times that
    test::expect_stable(run.series, lim);
    // The calibration holds during the shear: sigma22 = -p0 keeps the mean overlap near 5%.
    for (double v : run.series.mean_overlap) EXPECT_NEAR(v, 0.05, 0.015);
    RecordProperty("mean_overlap_final", std::to_string(run.series.mean_overlap.back()));
}

TEST(StabilityContacts, StiffestTangentialSpringAtTheLargestTimeStepFraction) {
    const auto run = short_shear("kt10", {{"kt_over_kn", 10.0}}, {{"time_step_fraction", 0.35}});
    test::StabilityLimits lim;
    lim.particles = test::kTinyParticles;
    // kt = 10 kn enters the servo's stiffness K22. At fraction 0.35 the servo's per-step gain is
    // 0.175, the default's time constant: measured mean lag 0.8 %, worst row 9.9 % (with the
    // per-step gain of 0.05 that the runner used before: 2.8 % and 23 %).
    lim.sigma22_rel_tol = 0.15;
    lim.sigma22_mean_tol = 0.02;
    test::expect_stable(run.series, lim);
}

TEST(StabilityContacts, ServoSettlesInTheSamePhysicalTimeAtEveryTimeStepFraction) {
    // numerics.servo_gain fixes the servo's time constant, not its per-step gain
    // (run::servo_gain_per_step): a step of the target, taken at one strain rate, must be
    // reached at the same strain (i.e. time) whatever the step. The packing was made at p0; the
    // target is 1.2 p0, so the servo first closes a 17 % error.
    auto settle_strain = [](const std::string& name, double fraction, double servo_gain) {
        auto s = test::tiny_spec("I");
        s["loading"]["sigma22"] = -1.2;
        s["loading"]["gamma_max"] = 0.002;
        s["loading"]["rate"] = {{"inertial_number", 1e-3}};
        s["numerics"] = {{"time_step_fraction", fraction}, {"servo_gain", servo_gain}};
        s["outputs"] = {{"timeseries_interval", 1e-5}, {"profile_interval", 0.002}, {"slices", 8}};
        const auto run = test::run_case(name, s);
        const auto& t = run.series;
        for (std::size_t k = 0; k < t.sigma22.size(); ++k)
            if (std::abs(t.sigma22[k] / -1.2 - 1.0) < 0.04) return t.gamma[k];
        return 1.0;  // never: fails below
    };
    const double at_01 = settle_strain("servo_f01", 0.1, 0.05);
    const double at_03 = settle_strain("servo_f03", 0.3, 0.05);
    // The per-step gain of fraction 0.1 kept at 0.3, i.e. a servo three times slower in physical
    // time: what the runner did before, and what this test must tell apart.
    const double at_03_per_step = settle_strain("servo_f03_per_step", 0.3, 0.05 / 3.0);
    std::printf(
        "strain to within 4 %% of sigma22's target: fraction 0.1 %.2e, 0.3 %.2e, 0.3 with "
        "0.1's per-step gain %.2e\n",
        at_01, at_03, at_03_per_step);
    RecordProperty("settle_f01", std::to_string(at_01));
    RecordProperty("settle_f03", std::to_string(at_03));
    RecordProperty("settle_f03_per_step", std::to_string(at_03_per_step));
    EXPECT_LT(at_01, 0.002) << "the servo never settled";
    EXPECT_NEAR(at_03 / at_01, 1.0, 0.25);
    EXPECT_GT(at_03_per_step / at_01, 2.0) << "the settling strain does not tell the servo's speed";
}

TEST(StabilityContacts, FrictionZeroAndOneOnTheStoredExamplePacking) {
    // The examples' 400-disk packing, reused by id with another friction (a stored assembly
    // keeps its stiffness and takes the spec's friction).
    auto base = test::base_spec("I");
    const auto parsed = spec::parse_experiment(test::canonical(base));
    const auto cache = std::filesystem::path(DEMLAB_TEST_CACHE) / "assemblies";
    const std::string id = run::prepare_assembly(parsed, cache, 1, {}).id;
    double peak[2] = {0.0, 0.0};
    for (int k = 0; k < 2; ++k) {
        auto s = test::base_spec("I");
        s["assembly"] = {{"stored", {{"id", id}}}};
        s["material"]["friction"] = k == 0 ? 0.0 : 1.0;
        s["loading"]["gamma_max"] = 0.02;
        s["loading"]["rate"] = {{"inertial_number", 1e-3}};
        s["outputs"] = {{"timeseries_interval", 2e-4}, {"profile_interval", 0.01}, {"slices", 8}};
        const auto run = test::run_case(k == 0 ? "mu0" : "mu1", s);
        test::StabilityLimits lim;
        lim.sigma22_rel_tol = 0.03;
        lim.tag = k == 0 ? "mu0_" : "mu1_";
        test::expect_stable(run.series, lim);
        peak[k] = run.result.summary["peak_sigma21"].get<double>();
    }
    // Frictionless disks have a small but finite shear strength; friction 1 a much larger one.
    EXPECT_GT(peak[0], 0.02);
    EXPECT_LT(peak[0], 0.25);
    EXPECT_GT(peak[1], peak[0] + 0.1);
    RecordProperty("peak_sigma21_mu0", std::to_string(peak[0]));
    RecordProperty("peak_sigma21_mu1", std::to_string(peak[1]));
}
