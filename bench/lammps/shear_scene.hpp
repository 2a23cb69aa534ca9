#pragma once
// The cross-check scene, run by demlab and by LAMMPS from the same packing: l1 fixed, sigma22 held
// at -p0 by a servo on the cell height, simple shear at a constant rate dA/dt, linear
// spring-dashpot contacts with Coulomb friction in LAMMPS' gran/hooke/history conventions, no local
// damping. Both codes start from the positions of the exported LAMMPS data file, at rest in the
// affine shear field and without tangential contact history (a data file cannot carry it).
//
// Stress signs: everything is reported in demlab's convention (tension positive) divided by p0.
// LAMMPS' `compute pressure NULL virial` is positive in compression and its xy element is
// (1/A) sum (x_i - x_j)_x f_y, i.e. minus demlab's s12; sigma21 = s21 and s12 differ only by the
// net contact torques, which vanish in equilibrium.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "dem/simulation.hpp"

namespace demlab::crosscheck {

struct SceneOptions {
    double shear_rate = 1e-3;  ///< dA/dt (1/time); the inertial number for d = rho = p0 = 1
    double gamma_n = -1.0;     ///< LAMMPS gamma_n (1/time); < 0: half of critical for two D50 disks
    double gamma_max = 0.02;   ///< strain of the run (ignored when steps > 0)
    double dgamma = 0.001;     ///< strain between samples
    std::int64_t steps = 0;    ///< > 0: run exactly this many steps instead of to gamma_max
    double gain = 0.05;        ///< servo: fraction of the deadbeat correction applied per step
    double max_rate_factor = 10.0;  ///< servo strain-rate cap = factor * shear_rate
};

struct ShearScene {
    std::string lammps_data;       ///< the exported packing (to_lammps_data)
    std::vector<dem::Disk> disks;  ///< read back from lammps_data: both codes start from it
    dem::Cell cell;
    double density = 1.0;  ///< mass per unit area of the disks
    dem::ContactLaw law;   ///< kn, kt = kn, mu, gamma_n, lammps_conventions = true
    double dt = 0.0;
    double skin = 0.1;
    double p0 = 1.0;  ///< servo target: sigma22 = -p0
    double shear_rate = 0.0;
    double gain = 0.05;
    double max_rate = 0.0;
    double stiffness22 = 0.0;  ///< K22 (stress per unit strain) of the initial contacts
    double total_mass = 0.0;
    std::int64_t steps = 0;
    std::int64_t sample_every = 0;
};

/// A copy of `packing` (positions, radii, cell, law, numerics; no contact history, which the scene
/// drops anyway) with the disk of id `id` moved by dx along x1.
dem::Simulation perturbed_copy(const dem::Simulation& packing, std::size_t id, double dx);

/// Builds the scene from a demlab packing (its kn, dt, skin, p0 = 1). Throws
/// std::invalid_argument naming the option for out-of-range options.
ShearScene make_shear_scene(const dem::Simulation& packing, const SceneOptions& options);

struct Sample {
    std::int64_t step = 0;
    double gamma = 0.0;  ///< shear strain since the start, shear_rate * step * dt
    double s12 = 0.0;    ///< p0; the element both codes report (LAMMPS: -pxy)
    double s21 = 0.0;    ///< p0; the paper's sigma21 (demlab only; = s12 for LAMMPS)
    double s22 = 0.0;    ///< p0
    double l2 = 0.0;     ///< cell height
};

struct CodeRun {
    std::vector<Sample> samples;  ///< at steps 0, M, 2M, ... (M = sample_every)
    double loop_s = 0.0;          ///< wall seconds of the time-stepping loop
    double cpu_s = 0.0;           ///< CPU seconds of the loop (LAMMPS: loop time x its "% CPU")
    double process_wall_s = 0.0;  ///< LAMMPS: whole child including start-up; demlab: = loop_s
    double process_cpu_s = 0.0;   ///< LAMMPS: user + system CPU of the child; demlab: = cpu_s
    double pair_s = 0.0;          ///< LAMMPS: "Pair" section of the loop (wall)
    double modify_s = 0.0;        ///< LAMMPS: "Modify" section (integration, deform, servo)
    std::int64_t steps = 0;
};

/// Runs the scene in demlab with `threads` force-loop threads.
CodeRun run_demlab(const ShearScene& scene, int threads);

/// The LAMMPS input script for the scene, reading the packing from `data_file`.
std::string lammps_shear_input(const ShearScene& scene, const std::string& data_file);

/// Writes data file and input into `workdir`, runs `lmp` on one MPI rank (OMP_NUM_THREADS=1) and
/// reads its log. Throws std::runtime_error with LAMMPS' message if it fails, or if the total mass
/// LAMMPS reports differs from demlab's (the 2D mass convention check).
CodeRun run_lammps(const ShearScene& scene, const std::filesystem::path& lmp,
                   const std::filesystem::path& workdir);

struct Agreement {
    std::size_t samples = 0;
    double peak_s12 = 0.0;      ///< max |s12| of demlab over the compared samples
    double max_diff_s12 = 0.0;  ///< max |s12 demlab - s12 LAMMPS|
    double max_diff_s22 = 0.0;  ///< max |s22 demlab - s22 LAMMPS|
    double max_asym = 0.0;      ///< max |s21 - s12| of demlab
    double servo_demlab = 0.0;  ///< max |s22 / p0 + 1| of demlab
    double servo_lammps = 0.0;  ///< max |s22 / p0 + 1| of LAMMPS
    double relative_s12() const { return peak_s12 > 0.0 ? max_diff_s12 / peak_s12 : 0.0; }
};

/// Compares samples of equal step with gamma <= gamma_max (steps present in both runs).
Agreement compare_runs(const CodeRun& demlab, const CodeRun& lammps, double gamma_max);

}  // namespace demlab::crosscheck
