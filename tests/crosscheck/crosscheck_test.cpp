// demlab against LAMMPS on the same scenes: a two-disk head-on collision (restitution, contact
// duration) and a short stretch of stress-controlled simple shear of a small packing (sigma21,
// sigma22). Skipped when /usr/bin/lmp is not installed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "assembly/generator.hpp"
#include "assembly/io.hpp"
#include "lammps_log.hpp"
#include "shear_scene.hpp"
#include "support/test_assembly.hpp"
#include "two_disk.hpp"

namespace demlab::crosscheck {
namespace {

const std::filesystem::path kLmp = "/usr/bin/lmp";

// A scratch directory for LAMMPS' files, removed afterwards.
struct ScratchDir {
    std::filesystem::path path;
    explicit ScratchDir(const std::string& name)
        : path(std::filesystem::temp_directory_path() /
               ("demlab-crosscheck-" + name + "-" + std::to_string(::getpid()))) {
        std::filesystem::create_directories(path);
    }
    ~ScratchDir() {
        std::error_code ec;
        std::filesystem::remove_all(path, ec);
    }
};

// The seeded small packing of the physics tests (test::small_params), cached here as positions,
// radii, kn and dt in text. Not test::small_assembly(): it goes through
// Simulation::restore_state, whose Reader::vec calls memcpy(nullptr, ..., 0) for the empty
// body-force arrays, which UBSan (the CI build) aborts on (src/dem/checkpoint.cpp:51). The scene
// uses only positions, radii, kn and dt and starts without contact history anyway.
dem::Simulation seeded_packing(std::int64_t particles, std::uint64_t seed) {
    const std::filesystem::path dir(DEMLAB_TEST_CACHE);
    std::filesystem::create_directories(dir);
    const auto file =
        dir / ("crosscheck-" + std::to_string(particles) + "-" + std::to_string(seed) + ".xyr");
    if (!std::filesystem::exists(file)) {
        const auto a = assembly::generate(test::small_params(particles, seed));
        std::ostringstream os;
        os.precision(17);
        os << "# kn " << a.sim.contact_law().kn << "\n# dt " << a.sim.dt() << "\n"
           << assembly::to_xyr(a.sim);
        const auto tmp = file.string() + ".tmp." + std::to_string(::getpid());
        std::ofstream(tmp) << os.str();
        std::filesystem::rename(tmp, file);  // atomic: parallel tests may both write it
    }
    const std::string text = read_text_file(file.string());
    double kn = 0.0, dt = 0.0;
    std::istringstream head(text);
    std::string hash, key;
    head >> hash >> key >> kn >> hash >> key >> dt;
    if (!(kn > 0.0 && dt > 0.0)) throw std::runtime_error("bad cache file " + file.string());
    const auto imported = assembly::from_xyr(text);
    dem::ContactLaw law;
    law.kn = law.kt = kn;
    return dem::Simulation(imported.disks, imported.cell, law,
                           {dt, 0.0, test::small_params(particles, seed).skin, 1}, 1.0);
}

#define SKIP_WITHOUT_LAMMPS()                                                     \
    if (!std::filesystem::exists(kLmp))                                           \
    GTEST_SKIP() << kLmp                                                          \
                 << " not found: install the Debian package 'lammps' to run the " \
                    "cross-check"

TEST(CrossCheckLammps, TwoDiskCollisionMatches) {
    SKIP_WITHOUT_LAMMPS();
    ScratchDir dir("pair");
    CollisionParams p;  // kn 1000, gamma_n 20 (e ~ 0.53), 2 % of sqrt(m/kn) per step
    const CollisionResult theory = collide_theory(p);
    const CollisionResult d = collide_demlab(p);
    const CollisionResult l = collide_lammps(p, kLmp, dir.path);
    // Both codes integrate the same discrete dynamics (leap-frog and velocity Verlet give the same
    // positions; the dashpot sees the same half-step velocity), so they agree to rounding: the
    // same contact steps and restitution to 1e-9.
    EXPECT_EQ(d.contact_steps, l.contact_steps);
    EXPECT_NEAR(d.restitution, l.restitution, 1e-9);
    // Against the continuous oscillator: contact time to a step, restitution to O(dt).
    EXPECT_NEAR(d.contact_time, theory.contact_time, 1.01 * d.dt);
    EXPECT_NEAR(d.restitution, theory.restitution, 0.01);
    EXPECT_GT(d.contact_steps, 50);  // resolved: ~80 steps
    std::printf(
        "two disks: contact steps demlab %lld LAMMPS %lld theory %.2f; e demlab %.12f "
        "LAMMPS %.12f theory %.6f\n",
        static_cast<long long>(d.contact_steps), static_cast<long long>(l.contact_steps),
        theory.contact_time / theory.dt, d.restitution, l.restitution, theory.restitution);
}

TEST(CrossCheckLammps, ObliqueCollisionMatches) {
    SKIP_WITHOUT_LAMMPS();
    ScratchDir dir("oblique");
    CollisionParams p;
    // Slow (peak overlap 0.04 % of r) so that the lever-arm difference below stays small; the
    // linear law is otherwise scale-free. Sticks, then slides: spring, Coulomb cap and inertia act.
    p.speed = 0.02;
    p.tangential_speed = 0.01;
    const CollisionResult d = collide_demlab(p);
    const CollisionResult l = collide_lammps(p, kLmp, dir.path);
    std::printf(
        "oblique: spin demlab %.9f LAMMPS %.9f; tangential ratio demlab %.9f LAMMPS %.9f; "
        "e demlab %.9f LAMMPS %.9f\n",
        d.spin, l.spin, d.tangential, l.tangential, d.restitution, l.restitution);
    ASSERT_GT(std::abs(d.spin), 0.2 * p.tangential_speed / p.radius);  // the disks do spin up
    // LAMMPS' lever arm is the radius, demlab's r - overlap/2 (so that rigid rotation does not
    // slip); that shifts the tangential response by about the overlap ratio (0.18 % at speed
    // 0.1, 0.04 % here). A sphere's inertia (0.4 m r^2) instead of a disc's changes it by ~20 %.
    EXPECT_NEAR(d.spin, l.spin, 0.005 * std::abs(l.spin));
    EXPECT_NEAR(d.tangential, l.tangential, 0.005);
    EXPECT_NEAR(d.restitution, l.restitution, 1e-5);  // the normal turns: weak coupling
}

TEST(CrossCheckLammps, ShortShearAgrees) {
    SKIP_WITHOUT_LAMMPS();
    ScratchDir dir("shear");
    const dem::Simulation packing = seeded_packing(400, 7);
    SceneOptions o;
    o.shear_rate = 1e-3;  // I = 1e-3: the servo holds sigma22 to ~0.3 %
    o.gamma_max = 0.003;
    o.dgamma = 0.0005;
    const ShearScene scene = make_shear_scene(packing, o);
    const CodeRun d = run_demlab(scene, 1);
    const CodeRun l = run_lammps(scene, kLmp, dir.path);
    const Agreement a = compare_runs(d, l, o.gamma_max);
    ASSERT_GE(a.samples, 5u);
    const double final_s21 = std::abs(d.samples.back().s21);
    std::printf(
        "shear: %zu samples, final sigma21 %.5f p0, max |ds12| %.2e p0 (%.3f %%), max "
        "|ds22| %.2e p0, servo demlab %.2e LAMMPS %.2e, asym %.2e\n",
        a.samples, final_s21, a.max_diff_s12, 100.0 * a.max_diff_s12 / final_s21, a.max_diff_s22,
        a.servo_demlab, a.servo_lammps, a.max_asym);
    ASSERT_GT(final_s21, 0.2);  // the packing did carry shear (about 0.35 p0 at 0.3 %)
    // Tolerance: the codes differ by modelling details that each shift sigma21 by well under
    // 0.5 % over this horizon (lever arm r vs r - overlap/2, LAMMPS' servo with the initial K22
    // instead of the current one, its tilt rate rate*l2(0) instead of d(A l2)/dt, dilation
    // through the seam instead of affinely); chaotic divergence is still negligible at 0.3 %.
    // Measured: 0.12 %. LAMMPS' default kt = 2/7 kn gives 15 %; the moment of inertia hardly
    // matters here (0.16 % with a sphere's), which is why the oblique collision checks it.
    EXPECT_LT(a.max_diff_s12, 0.01 * final_s21)
        << "max |s12 demlab - s12 LAMMPS| = " << a.max_diff_s12 << " p0";
    EXPECT_LT(a.max_diff_s22, 0.002) << "sigma22 differs by " << a.max_diff_s22 << " p0";
    EXPECT_LT(a.servo_lammps, 0.005);
    EXPECT_LT(a.servo_demlab, 0.005);
    // The paper's sigma21 and the element LAMMPS reports agree in quasi-static shear.
    EXPECT_LT(a.max_asym, 0.002 * final_s21);
}

TEST(CrossCheckLammpsLog, ErrorsAndTimingAreRead) {
    // No LAMMPS needed: the log reader must surface LAMMPS' own error message and read the
    // thermo table, the loop time and the CPU share that the benchmark reports.
    try {
        parse_lammps_log("LAMMPS (29 Sep 2021)\nERROR: Unknown pair style foo (src/force.cpp:1)\n");
        FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("Unknown pair style foo"), std::string::npos);
    }
    const LammpsLog log = parse_lammps_log(
        "print \"DEMLAB total_mass 3.5\"\nDEMLAB total_mass 3.5\n"
        "Step c_p[4] Ly \n       0 -0.5 10 \n      10 -0.25 10.5 \n"
        "Loop time of 1.5 on 1 procs for 10 steps with 2 atoms\n\n"
        "Pair    | 1.2        | 1.2        | 1.2        |   0.0 | 80.00\n"
        "97.5% CPU use with 1 MPI tasks x 1 OpenMP threads\n");
    ASSERT_EQ(log.rows.size(), 2u);
    EXPECT_EQ(log.rows[1][log.column("c_p[4]")], -0.25);
    EXPECT_EQ(log.loop_seconds, 1.5);
    EXPECT_EQ(log.loop_steps, 10);
    EXPECT_EQ(log.cpu_percent, 97.5);
    EXPECT_EQ(log.section_seconds.at("Pair"), 1.2);
    EXPECT_EQ(log.values.at("total_mass"), 3.5);
    EXPECT_THROW(log.column("Xy"), std::runtime_error);
    EXPECT_THROW(parse_lammps_log("Step Ly\n 0 1\n"), std::runtime_error);  // run unfinished
}

}  // namespace
}  // namespace demlab::crosscheck
