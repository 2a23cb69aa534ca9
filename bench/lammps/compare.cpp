// Side-by-side demlab / LAMMPS: the same packing, the same contact law and the same sheared,
// stress-controlled periodic cell in both codes; wall and CPU time per particle-step and the
// sigma21/p0 curves. See bench/lammps/README.md.
//
// Usage: lammps_compare --particles 2000 [--gamma-max 0.02 | --steps N] [--inertial 1e-3]
//        [--gamma-n G] [--threads 1] [--repeats 3] [--lmp /usr/bin/lmp] [--demlab-only]
// --demlab-only runs demlab alone and prints its curve: the slow reference of
// bench/speed_vs_error/lammps_front.py.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_common.hpp"
#include "shear_scene.hpp"

namespace {
double median(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}
/// Running maxima over 0..gamma of |s12 a - s12 b| / peak: demlab against LAMMPS, and each code
/// against its own perturbed runs (the largest over them: the noise floor). demlab-LAMMPS is
/// "within" where it does not exceed the larger of the two codes' floors.
void print_noise_floor(const demlab::crosscheck::CodeRun& d, const demlab::crosscheck::CodeRun& l,
                       const std::vector<demlab::crosscheck::CodeRun>& dp,
                       const std::vector<demlab::crosscheck::CodeRun>& lp, double gamma_max,
                       double peak, double perturbation) {
    namespace cc = demlab::crosscheck;
    const auto own = [&](const cc::CodeRun& base, const std::vector<cc::CodeRun>& runs, double g) {
        double worst = 0.0;
        for (const auto& r : runs)
            worst = std::max(worst, cc::compare_runs(base, r, g).max_diff_s12);
        return worst / peak;
    };
    std::printf(
        "\n# noise floor: each code against %zu runs of itself, each with one disk moved by %.0e "
        "D50; max |ds12| / peak over 0..gamma\n%10s %14s %14s %14s %10s %9s\n",
        dp.size(), perturbation, "gamma %", "demlab-LAMMPS", "demlab-own", "LAMMPS-own", "ratio",
        "verdict");
    bool all_within = true;
    const int rows = std::max(1, static_cast<int>(std::ceil(gamma_max / 0.005 - 1e-6)));
    for (int k = 1; k <= rows; ++k) {
        const double g = std::min(0.005 * k, gamma_max);
        const double cross = cc::compare_runs(d, l, g).max_diff_s12 / peak;
        const double own_d = own(d, dp, g), own_l = own(l, lp, g);
        const double floor = std::max(own_d, own_l);
        const bool within = cross <= floor;
        all_within = all_within && within;
        std::printf("%10.2f %14.4f %14.4f %14.4f %10.3g %9s\n", 100.0 * g, cross, own_d, own_l,
                    floor > 0.0 ? cross / floor : 0.0, within ? "within" : "OUTSIDE");
    }
    std::printf("# demlab-LAMMPS %s the noise floor over 0..%.3g%%\n",
                all_within ? "stays within" : "leaves", 100.0 * gamma_max);
}
}  // namespace

int main(int argc, char** argv) {
    namespace cc = demlab::crosscheck;
    CLI::App app{"demlab vs LAMMPS: speed and sigma21 of the same sheared packing"};
    std::int64_t particles = 2000;
    std::uint64_t seed = 1;
    cc::SceneOptions opt;
    int threads = 1;
    int repeats = 1;
    std::string lmp = "/usr/bin/lmp";
    std::string cache = "build/bench-cache";
    std::string work = "build/lammps-compare";
    bool curve = true;
    bool demlab_only = false;
    int perturbed_runs = 3;
    double perturbation = 1e-13;
    app.add_option("--particles", particles, "assembly size (cached_assembly)");
    app.add_option("--seed", seed, "assembly seed");
    app.add_option("--gamma-max", opt.gamma_max, "shear strain of the run");
    app.add_option("--dgamma", opt.dgamma, "strain between samples");
    app.add_option("--steps", opt.steps, "run exactly this many steps (overrides --gamma-max)");
    app.add_option("--inertial", opt.shear_rate, "shear rate dA/dt (= inertial number)");
    app.add_option("--gamma-n", opt.gamma_n,
                   "LAMMPS gamma_n (1/time); default: half of critical for two D50 disks");
    app.add_option("--gain", opt.gain, "servo gain (fraction of deadbeat)");
    app.add_option("--threads", threads, "demlab force-loop threads");
    app.add_option("--repeats", repeats, "interleaved runs of each code (medians reported)");
    app.add_option("--lmp", lmp, "LAMMPS executable");
    app.add_option("--cache", cache, "assembly cache directory");
    app.add_option("--workdir", work, "where the LAMMPS files go");
    app.add_flag("!--no-curve", curve, "do not print the sigma21 table");
    app.add_flag("--demlab-only", demlab_only, "run demlab alone (a reference curve)");
    app.add_option("--perturbed-runs", perturbed_runs,
                   "runs of each code with one disk (id k) moved, measuring each code's own "
                   "chaotic spread (0: none)");
    app.add_option("--perturbation", perturbation,
                   "x1 displacement (D50) of the moved disk in the perturbed runs");
    CLI11_PARSE(app, argc, argv);
    if (repeats < 1) {
        std::fprintf(stderr, "--repeats must be >= 1\n");
        return 2;
    }
    if (!demlab_only && !std::filesystem::exists(lmp)) {
        std::fprintf(stderr, "--lmp: %s not found (Debian package lammps)\n", lmp.c_str());
        return 2;
    }
    try {
        const auto packing = demlab::bench::cached_assembly(particles, seed, cache, 1);
        const cc::ShearScene scene = cc::make_shear_scene(packing, opt);
        // The same scene with disk k moved by `perturbation`: a sheared packing is chaotic, so two
        // codes can only be asked to agree as closely as one code agrees with itself.
        std::vector<cc::ShearScene> perturbed;
        for (int k = 0; k < perturbed_runs; ++k)
            perturbed.push_back(
                cc::make_shear_scene(cc::perturbed_copy(packing, k, perturbation), opt));
        const auto n = static_cast<double>(scene.disks.size());
        std::printf(
            "# command: lammps_compare --particles %lld --seed %llu --steps %lld --dgamma %.17g "
            "--inertial %.17g --gamma-n %.17g --gain %.17g --threads %d --repeats %d\n",
            static_cast<long long>(particles), static_cast<unsigned long long>(seed),
            static_cast<long long>(scene.steps), opt.dgamma, scene.shear_rate,
            scene.law.normal_damping, scene.gain, threads, repeats);
        std::printf(
            "# scene: %zu disks, l1 %.4f l2 %.4f, kn/p0 %.2f, dt %.6g, skin %.3g, "
            "K22/p0 %.2f, sample every %lld steps (dgamma %.3g)\n",
            scene.disks.size(), scene.cell.l1(), scene.cell.l2(), scene.law.kn, scene.dt,
            scene.skin, scene.stiffness22, static_cast<long long>(scene.sample_every),
            scene.shear_rate * scene.dt * static_cast<double>(scene.sample_every));
        std::fflush(stdout);

        const double ps = n * static_cast<double>(scene.steps);
        if (demlab_only) {
            const cc::CodeRun d = cc::run_demlab(scene, threads);
            std::printf("# demlab only: loop %.3f s (cpu %.3f), %.2f ns/p-step (cpu %.2f)\n",
                        d.loop_s, d.cpu_s, d.loop_s * 1e9 / ps, d.cpu_s * 1e9 / ps / threads);
            std::printf("\n%10s %12s %12s %12s\n", "gamma %", "s21/p0 dem", "s12/p0 dem",
                        "s22/p0 dem");
            for (const auto& x : d.samples)
                std::printf("%10.4f %12.6f %12.6f %12.6f\n", 100.0 * x.gamma, x.s21, x.s12, x.s22);
            return 0;
        }
        std::vector<double> dw, dc, lw, lc, lpw, lpc, lpair, lmod;
        cc::CodeRun first_d, first_l;
        bool reproducible = true;
        for (int r = 0; r < repeats; ++r) {
            // Alternate the order so that slow phases of a shared machine hit both codes.
            cc::CodeRun d, l;
            if (r % 2 == 0) {
                l = cc::run_lammps(scene, lmp, work);
                d = cc::run_demlab(scene, threads);
            } else {
                d = cc::run_demlab(scene, threads);
                l = cc::run_lammps(scene, lmp, work);
            }
            dw.push_back(d.loop_s * 1e9 / ps);
            dc.push_back(d.cpu_s * 1e9 / ps / threads);
            lw.push_back(l.loop_s * 1e9 / ps);
            lc.push_back(l.cpu_s * 1e9 / ps);
            lpw.push_back(l.process_wall_s);
            lpc.push_back(l.process_cpu_s);
            lpair.push_back(l.pair_s / l.loop_s);
            lmod.push_back(l.modify_s / l.loop_s);
            std::printf(
                "# repeat %d: demlab loop %.3f s (cpu %.3f); LAMMPS loop %.3f s (cpu %.3f), "
                "whole child %.3f s (cpu %.3f)\n",
                r + 1, d.loop_s, d.cpu_s, l.loop_s, l.cpu_s, l.process_wall_s, l.process_cpu_s);
            std::fflush(stdout);
            if (r == 0) {
                first_d = d;
                first_l = l;
            } else {
                reproducible = reproducible && d.samples.back().s12 == first_d.samples.back().s12 &&
                               l.samples.back().s12 == first_l.samples.back().s12;
            }
        }

        std::printf("\n%-8s %7s %7s %10s %11s %11s %12s %12s\n", "code", "disks", "threads",
                    "loop s", "ns/p-step", "cpu-ns/p-st", "ratio(wall)", "ratio(cpu)");
        std::printf("%-8s %7zu %7d %10.3f %11.2f %11.2f %12s %12s\n", "demlab", scene.disks.size(),
                    threads, median(dw) * ps * 1e-9, median(dw), median(dc), "", "");
        std::printf("%-8s %7zu %7d %10.3f %11.2f %11.2f %12.2f %12.2f\n", "LAMMPS",
                    scene.disks.size(), 1, median(lw) * ps * 1e-9, median(lw), median(lc),
                    median(lw) / median(dw), median(lc) / median(dc));
        std::printf(
            "# medians of %d interleaved runs; ratio = LAMMPS / demlab per particle-step. "
            "LAMMPS loop: Pair %.0f%%, Modify (integrate, deform, servo) %.0f%%; whole "
            "child incl. start-up %.3f s wall, %.3f s cpu\n",
            repeats, 100.0 * median(lpair), 100.0 * median(lmod), median(lpw), median(lpc));
        if (repeats > 1)
            std::printf("# repeated runs %s\n",
                        reproducible ? "gave identical stresses" : "DIFFERED (non-deterministic)");

        const double gmax = scene.shear_rate * scene.dt * static_cast<double>(scene.steps);
        const cc::Agreement a = cc::compare_runs(first_d, first_l, gmax);
        if (curve) {
            std::printf("\n%10s %12s %12s %12s %12s %12s %12s\n", "gamma %", "s21/p0 dem",
                        "s12/p0 dem", "s12/p0 lmp", "diff/peak", "s22/p0 dem", "s22/p0 lmp");
            for (const auto& x : first_d.samples) {
                const auto it = std::find_if(first_l.samples.begin(), first_l.samples.end(),
                                             [&](const auto& y) { return y.step == x.step; });
                if (it == first_l.samples.end()) continue;
                std::printf("%10.4f %12.6f %12.6f %12.6f %12.5f %12.6f %12.6f\n", 100.0 * x.gamma,
                            x.s21, x.s12, it->s12,
                            a.peak_s12 > 0 ? (x.s12 - it->s12) / a.peak_s12 : 0.0, x.s22, it->s22);
            }
        }
        std::printf(
            "\n# agreement over 0..%.3g%% strain (%zu samples): max |s12 dem - s12 lmp| / "
            "peak |s12| = %.4f (peak %.5f p0); max |s22 dem - s22 lmp| = %.5f p0\n",
            100.0 * gmax, a.samples, a.relative_s12(), a.peak_s12, a.max_diff_s22);
        std::printf(
            "# servo: max |s22/p0 + 1| demlab %.5f, LAMMPS %.5f; demlab max |s21 - s12| = "
            "%.2e p0\n",
            a.servo_demlab, a.servo_lammps, a.max_asym);
        if (!perturbed.empty()) {
            std::vector<cc::CodeRun> dp, lp;
            for (std::size_t k = 0; k < perturbed.size(); ++k) {
                dp.push_back(cc::run_demlab(perturbed[k], threads));
                lp.push_back(
                    cc::run_lammps(perturbed[k], lmp, work + "/perturbed" + std::to_string(k)));
            }
            print_noise_floor(first_d, first_l, dp, lp, gmax, a.peak_s12, perturbation);
        }
    } catch (const std::exception& e) {
        std::fprintf(stderr, "lammps_compare: %s\n", e.what());
        return 1;
    }
}
