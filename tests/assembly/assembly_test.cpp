// The packing generator and the assembly file formats: the properties issue 3 asks of a packing
// (measured on a small one), the size law, determinism, and lossless import/export.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <vector>

#include "assembly/generator.hpp"
#include "assembly/io.hpp"
#include "assembly/size_distribution.hpp"
#include "support/test_assembly.hpp"

namespace demlab::assembly {
namespace {

TEST(SizeDistribution, DiametersStayInRangeAndTheAreaMedianIsTheUnit) {
    const auto d = sample_diameters(10020, 0.45, 1.40, 3);
    ASSERT_EQ(d.size(), 10020u);
    const auto [lo, hi] = std::minmax_element(d.begin(), d.end());
    // Rescaled so that the sample's own area median is 1: the bounds move by that factor only.
    EXPECT_GT(*lo, 0.45 * 0.97);
    EXPECT_LT(*hi, 1.40 * 1.03);
    EXPECT_NEAR(area_weighted_median(d), 1.0, 1e-12);
    // The law itself: its area median is 1 before any rescaling.
    const double k = area_median_exponent(0.45, 1.40);
    EXPECT_NEAR(k, -1.38, 0.05);
    const auto a = [k](double x) { return std::pow(x, k + 3.0); };  // area CDF up to a constant
    EXPECT_NEAR((a(1.0) - a(0.45)) / (a(1.40) - a(0.45)), 0.5, 1e-9);
}

TEST(SizeDistribution, RefusesBoundsThatCannotHaveMedianOne) {
    EXPECT_THROW(area_median_exponent(1.1, 1.4), std::invalid_argument);
    EXPECT_THROW(area_median_exponent(0.5, 0.9), std::invalid_argument);
}

// The paper's cell (§2.1): 10,020 disks at e = 0.172 with l2 = 2.5 l1 are "about 134 particle
// diameters" high; the power law makes them 128.6 D50 high (mean d² 0.717), the log-normal law
// of the same range and median 134 (0.779), and with it n = 8 reaches −(2π 8/134)² = −0.140.
TEST(SizeDistribution, ThePaperCellHeightLawMakesTheCell134D50High) {
    const double target = mean_square_diameter_for_height(134.0, 10020, 0.172, 2.5);
    EXPECT_NEAR(target, 0.7787, 1e-4);
    EXPECT_NEAR(law_mean_square_diameter(SizeLaw::power_law, 0.45, 1.40), 0.7174, 1e-4);
    const LogNormalSizes law = log_normal_sizes(0.45, 1.40, target);
    EXPECT_NEAR(log_normal_mean_square(0.45, 1.40, law), target, 1e-9);
    for (const SizeLaw l : {SizeLaw::power_law, SizeLaw::paper_cell_height}) {
        const auto d = sample_diameters(10020, 0.45, 1.40, 3, l);
        double sum = 0.0;
        for (double x : d) sum += x * x;
        const double mean_square = sum / static_cast<double>(d.size());
        const double l2 = std::sqrt(2.5 * 1.172 * 10020 * M_PI * 0.25 * mean_square);
        EXPECT_NEAR(area_weighted_median(d), 1.0, 1e-12);
        const auto [lo, hi] = std::minmax_element(d.begin(), d.end());
        EXPECT_GT(*lo, 0.45 * 0.97);
        EXPECT_LT(*hi, 1.40 * 1.03);
        // The law's own mean d² (what the reproduction plans l2 from) is the samples' to their
        // sampling error, about 0.3 % of a 10,020-disk mean of d²: the heights are 2 D50 apart.
        EXPECT_NEAR(law_mean_square_diameter(l, 0.45, 1.40), mean_square, 0.01 * mean_square);
        if (l == SizeLaw::power_law) {
            EXPECT_NEAR(l2, 128.6, 0.8) << size_law_name(l);
        } else {
            EXPECT_NEAR(l2, 134.0, 0.8) << size_law_name(l);
            EXPECT_NEAR(-std::pow(2 * M_PI * 8 / l2, 2), -0.140, 0.002);
        }
    }
    // The default law is unchanged: the same diameters as before the choice existed.
    EXPECT_EQ(sample_diameters(500, 0.45, 1.40, 9),
              sample_diameters(500, 0.45, 1.40, 9, SizeLaw::power_law));
    // Out of the family's reach (a mean d² below the power law's, or above 1): refused by name.
    for (const double unreachable : {0.70, 1.01}) try {
            (void)log_normal_sizes(0.45, 1.40, unreachable);
            ADD_FAILURE() << unreachable << " was accepted";
        } catch (const std::invalid_argument& e) {
            EXPECT_NE(std::string(e.what()).find("sizes"), std::string::npos) << e.what();
        }
}

TEST(Generator, SmallPackingIsDenseIsotropicCalibratedAndInEquilibrium) {
    auto params = test::small_params(400, 7);
    const Assembly a = generate(params);
    const AssemblyStats& s = a.stats;
    EXPECT_EQ(s.particles, 400);
    EXPECT_NEAR(s.void_ratio, params.target_void_ratio, params.void_ratio_tolerance);
    EXPECT_NEAR(s.void_ratio, void_ratio(a.sim), 1e-12);
    // Compaction keeps the aspect; the final equilibrium servos each axis on its own stress, which
    // moves it by a few per cent in a packing this small (2.1 % for this seed).
    EXPECT_NEAR(s.l2 / s.l1, params.aspect, 0.04 * params.aspect);
    // p0 = 1, isotropic to 1 % of p0, shear stress negligible.
    EXPECT_NEAR(s.sigma11, -1.0, 0.01);
    EXPECT_NEAR(s.sigma22, -1.0, 0.01);
    EXPECT_LT(std::abs(s.sigma11 - s.sigma22), 0.01);
    EXPECT_LT(std::abs(s.sigma21), 0.01);
    EXPECT_LT(s.unbalanced_force_ratio, params.max_unbalanced);
    // Stiffness calibrated to the paper's indentation, 0.11 % D50 within 10 %.
    EXPECT_NEAR(s.mean_overlap, params.indentation, 0.1 * params.indentation);
    // A jammed frictional packing: coordination between isostatic-frictional 3 and frictionless 4.
    EXPECT_GT(s.coordination_no_rattlers, 3.0);
    EXPECT_LT(s.coordination_no_rattlers, 4.6);
    EXPECT_GE(s.coordination_no_rattlers, s.coordination);
    EXPECT_EQ(a.sim.contact_law().friction, params.friction);
}

// Stiff packings: kn/p0 = 1e5 never settled when jammed at that stiffness (5e6 steps, unbalanced
// force 1e-2 at 500 disks); jammed at 1e3 and stiffened it takes ~0.4e6 steps. 1e7 is the
// schema's maximum.
TEST(Generator, StiffPackingsReachP0InEquilibrium) {
    for (const double kn : {1e5, 1e7}) {
        auto params = test::small_params(200, 3);
        params.kn_over_p0 = kn;
        params.max_steps = 2'000'000;
        const AssemblyStats s = generate(params).stats;
        EXPECT_EQ(s.kn_over_p0, kn);
        EXPECT_NEAR(s.sigma11, -1.0, 0.01) << kn;
        EXPECT_NEAR(s.sigma22, -1.0, 0.01) << kn;
        EXPECT_LT(s.unbalanced_force_ratio, params.max_unbalanced) << kn;
        EXPECT_NEAR(s.void_ratio, params.target_void_ratio, params.void_ratio_tolerance) << kn;
        // Overlaps scale as p0 / kn (about 0.8 D50 p0 / kn at z ~ 4, docs/physics.md).
        EXPECT_GT(s.mean_overlap * kn, 0.4) << kn;
        EXPECT_LT(s.mean_overlap * kn, 1.6) << kn;
        EXPECT_LT(s.steps, 1'500'000) << kn;
    }
}

// 100 disks of seed 1 come out too loose at zero friction from every placement (e 0.178-0.190):
// each attempt halved the compaction rate, so the steps doubled until the eighth compaction ran
// out of max_steps (16 s, "compaction did not reach p0"). Now the rate stops halving at an
// eighth and the accepted band widens by one tolerance per too-loose frictionless attempt.
TEST(Generator, ASmallPackingTooLooseForTheTargetEndsAsDenseAsItsPlacementsAllow) {
    auto params = test::small_params(100, 1);
    params.target_void_ratio = GenerateParams{}.target_void_ratio;  // the schema's defaults
    params.void_ratio_tolerance = GenerateParams{}.void_ratio_tolerance;
    const Assembly a = generate(params);
    const AssemblyStats& s = a.stats;
    EXPECT_GT(s.void_ratio, params.target_void_ratio + params.void_ratio_tolerance);
    EXPECT_LT(s.void_ratio, params.target_void_ratio + 4 * params.void_ratio_tolerance);
    EXPECT_LT(s.steps, 1'000'000);
    EXPECT_NEAR(s.sigma22, -1.0, 0.01);
    EXPECT_LT(s.unbalanced_force_ratio, params.max_unbalanced);
}

TEST(Generator, SameSeedSameBitsOtherSeedOtherPacking) {
    auto p = test::small_params(120, 11);
    const auto a = generate(p);
    const auto b = generate(p);
    EXPECT_EQ(a.sim.save_state(), b.sim.save_state());
    p.seed = 12;
    const auto c = generate(p);
    EXPECT_NE(a.sim.position(0).x, c.sim.position(0).x);
}

// A generation killed at a pause (the checkpoint hook throws: everything since the last saved
// state is lost, as with a kill -9) and resumed from its last saved state ends with the packing
// of the uninterrupted generation, to the bit, having run fewer steps. The kills land in every
// stage: compaction and its equilibrium, the stiffening rounds (kn above the compaction's cap),
// the indentation calibration rounds, the friction stage, under both relaxations, and in a
// second compaction attempt.
struct Killed {};

struct Uninterrupted {
    Assembly made;
    std::vector<std::string> stage_at_pause;  // the stage each pause was in, in order
};

Uninterrupted generate_recording(const GenerateParams& p) {
    std::string stage;
    std::vector<std::string> stages;
    Assembly a = generate(
        p, [&](const std::string& s, std::int64_t) { stage = s; },
        [&](const GenerationPause&) { stages.push_back(stage); });
    return {std::move(a), stages};
}

// Killed at pause `kill`, having saved its state every `every` pauses; resumed from that.
Assembly killed_and_resumed(const GenerateParams& p, std::size_t kill, std::size_t every) {
    std::vector<std::byte> saved;
    std::size_t pauses = 0;
    try {
        generate(p, {}, [&](const GenerationPause& at) {
            if (++pauses % every == 0) saved = at.state();
            if (pauses == kill) throw Killed{};
        });
        ADD_FAILURE() << "not killed at pause " << kill;
    } catch (const Killed&) {
    }
    return generate(p, {}, {}, saved);
}

// Kills at the last pause of each run of pauses in one stage (at most `max_kills` of them, spread
// over the generation), each resumed and compared with the uninterrupted generation.
AssemblyStats expect_resumes_bit_identically(const GenerateParams& p, const std::string& what,
                                             const std::set<std::string>& stages,
                                             std::size_t max_kills) {
    const Uninterrupted straight = generate_recording(p);
    const auto reference = straight.made.sim.save_state();
    EXPECT_EQ(straight.made.steps_run, straight.made.stats.steps);
    std::vector<std::size_t> kills;  // pause numbers, from 1
    const auto& at = straight.stage_at_pause;
    for (std::size_t k = 4; k < at.size(); ++k)
        if (k + 1 == at.size() || at[k + 1] != at[k]) kills.push_back(k + 1);
    if (kills.size() > max_kills) {
        std::vector<std::size_t> spread;
        for (std::size_t i = 0; i < max_kills; ++i)
            spread.push_back(kills[(i + 1) * kills.size() / max_kills - 1]);
        kills = spread;
    }
    std::set<std::string> killed_in;
    for (const std::size_t kill : kills) {
        const std::string& stage = at[kill - 1];
        killed_in.insert(stage);
        SCOPED_TRACE(what + ", killed in " + stage + " at pause " + std::to_string(kill));
        const Assembly resumed = killed_and_resumed(p, kill, 3);
        EXPECT_EQ(resumed.sim.save_state(), reference);
        EXPECT_EQ(resumed.stats.steps, straight.made.stats.steps);
        EXPECT_EQ(resumed.stats.compaction_friction, straight.made.stats.compaction_friction);
        EXPECT_GT(resumed.steps_run, 0);
        EXPECT_LT(resumed.steps_run, straight.made.stats.steps);
    }
    for (const std::string& s : stages) EXPECT_TRUE(killed_in.count(s)) << what << ": " << s;
    return straight.made.stats;
}

TEST(Generator, AKilledGenerationResumesToTheSamePackingInEveryStage) {
    auto calibrated = test::small_params(100, 5);  // indentation: calibration rounds
    // (Their friction stage comes to rest within its first check: no pause there.)
    const std::set<std::string> stages = {"compaction", "compaction equilibrium",
                                          "stiffness calibration"};
    expect_resumes_bit_identically(calibrated, "calibrated, local damping", stages, 8);
    calibrated.relaxation = Relaxation::fire;
    expect_resumes_bit_identically(calibrated, "calibrated, FIRE", stages, 8);
    auto stiff = test::small_params(100, 5);  // above the compaction's kn: stiffening rounds
    stiff.kn_over_p0 = 4e3;
    stiff.relaxation = Relaxation::fire;
    expect_resumes_bit_identically(stiff, "stiffened, FIRE", {"compaction", "stiffening"}, 8);
    // A void ratio the first compaction misses: later attempts (friction bisected, placements
    // made again), killed late in the generation, one of the kills in a friction stage.
    auto retried = test::small_params(100, 5);
    retried.target_void_ratio = 0.20;
    retried.void_ratio_tolerance = 0.004;
    const AssemblyStats made =
        expect_resumes_bit_identically(retried, "later attempts", {"friction"}, 3);
    EXPECT_GT(made.compaction_friction, 0.0);  // not the first attempt's
}

TEST(Generator, AResumeStateOfOtherParametersIsRefusedBeforeAnyStep) {
    auto p = test::small_params(100, 5);
    std::vector<std::byte> saved;
    try {
        generate(p, {}, [&](const GenerationPause& at) {
            saved = at.state();
            throw Killed{};
        });
    } catch (const Killed&) {
    }
    ASSERT_FALSE(saved.empty());
    auto other = p;
    other.seed = 6;
    EXPECT_THROW(generate(other, {}, {}, saved), StaleGenerationState);
    saved.resize(saved.size() / 2);
    EXPECT_THROW(generate(p, {}, {}, saved), StaleGenerationState);
}

TEST(Generator, BadParametersNameTheField) {
    GenerateParams p;
    p.particles = 1;
    try {
        generate(p);
        FAIL() << "accepted particles = 1";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("particles"), std::string::npos) << e.what();
    }
}

// Positions of a packing compared with an import, as the cell's reduced coordinates wrap.
void expect_same_disks(const dem::Simulation& sim, const ImportedAssembly& in, double tol) {
    ASSERT_EQ(in.disks.size(), sim.size());
    EXPECT_NEAR(in.cell.l1(), sim.cell().l1(), tol);
    EXPECT_NEAR(in.cell.l2(), sim.cell().l2(), tol);
    for (std::size_t k = 0; k < sim.size(); ++k) {
        // Files list disks by id.
        std::size_t i = 0;
        while (sim.ids()[i] != static_cast<std::int32_t>(k)) ++i;
        EXPECT_NEAR(in.disks[k].r, sim.radius(i), tol);
        // Same point modulo the lattice: compare reduced coordinates mod 1.
        const auto s_file = in.cell.to_reduced(in.disks[k].x, in.disks[k].y);
        const auto s_sim = sim.cell().to_reduced(sim.position(i).x, sim.position(i).y);
        for (double d : {s_file.x - s_sim.x, s_file.y - s_sim.y}) {
            EXPECT_NEAR(d - std::round(d), 0.0, tol) << "disk " << k;
        }
    }
}

TEST(AssemblyIo, XyrRoundTripIsExactToPrintedPrecision) {
    auto sim = test::small_assembly(400, 7);
    const auto text = to_xyr(sim);
    expect_same_disks(sim, from_xyr(text), 1e-12);
}

TEST(AssemblyIo, LammpsDataRoundTripsAndWritesDiskMassDensity) {
    auto sim = test::small_assembly(400, 7);
    const auto text = to_lammps_data(sim, 1.0);
    EXPECT_NE(text.find("400 atoms"), std::string::npos);
    expect_same_disks(sim, from_lammps_data(text), 1e-9);
}

TEST(AssemblyIo, BrokenFilesNameTheLine) {
    try {
        from_xyr("# demlab xyr 1\nbox 10 25 0\nparticles 2\n1 2 0.5\n");
        FAIL() << "accepted a truncated file";
    } catch (const std::invalid_argument& e) {
        EXPECT_NE(std::string(e.what()).find("particles"), std::string::npos) << e.what();
    }
    EXPECT_THROW(from_lammps_data("LAMMPS data\n\n3 atoms\n"), std::invalid_argument);
}

}  // namespace
}  // namespace demlab::assembly
