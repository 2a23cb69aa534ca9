#include "shear_scene.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>

#include "assembly/io.hpp"
#include "lammps_log.hpp"
#include "subprocess.hpp"

namespace demlab::crosscheck {

namespace {
double process_cpu_seconds() {
    timespec ts{};
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// K22 = (1/A) sum over contacts dy^2 (kn ny^2 + kt nx^2): the same affine stiffness demlab's servo
// computes every step. LAMMPS cannot afford it per step, so its servo uses this initial value.
double initial_stiffness22(const ShearScene& s) {
    dem::Simulation sim(s.disks, s.cell, s.law, {s.dt, 0.0, s.skin, 1}, s.density);
    sim.run(1);
    std::vector<std::size_t> index(sim.size());
    for (std::size_t i = 0; i < sim.size(); ++i) index[sim.ids()[i]] = i;
    const dem::Cell& c = sim.cell();
    double k = 0.0;
    for (const auto& f : sim.contact_forces()) {
        const dem::Vec2 xi = sim.position(index[f.id_i]), xj = sim.position(index[f.id_j]);
        dem::Vec2 ds = c.to_reduced(xj.x - xi.x, xj.y - xi.y);
        ds.x -= std::round(ds.x);
        ds.y -= std::round(ds.y);
        const dem::Vec2 d = c.to_real(ds.x, ds.y);
        const double dist = std::hypot(d.x, d.y);
        const double dy = dist * f.ny;
        k += dy * dy * (s.law.kn * f.ny * f.ny + s.law.kt * f.nx * f.nx);
    }
    return k / c.area();
}

std::string fmt(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
}
}  // namespace

dem::Simulation perturbed_copy(const dem::Simulation& packing, std::size_t id, double dx) {
    std::vector<dem::Disk> disks(packing.size());
    for (std::size_t i = 0; i < packing.size(); ++i) {
        const dem::Vec2 x = packing.position(i);
        disks[packing.ids()[i]] = {x.x, x.y, packing.radius(i)};
    }
    disks.at(id).x += dx;
    const double density = packing.mass(0) / (M_PI * packing.radius(0) * packing.radius(0));
    return dem::Simulation(disks, packing.cell(), packing.contact_law(), packing.numerics(),
                           density);
}

ShearScene make_shear_scene(const dem::Simulation& packing, const SceneOptions& o) {
    auto bad = [](const std::string& what) { throw std::invalid_argument(what); };
    if (!(o.shear_rate > 0.0) || !std::isfinite(o.shear_rate))
        bad("--inertial (shear rate) must be > 0, got " + fmt(o.shear_rate));
    if (!(o.gamma_n < 0.0 || std::isfinite(o.gamma_n)))
        bad("--gamma-n must be finite and >= 0 (or negative for the default)");
    if (!(o.gamma_max > 0.0 && o.gamma_max <= 0.5))
        bad("--gamma-max must be in (0, 0.5], got " + fmt(o.gamma_max));
    if (!(o.dgamma > 0.0 && o.dgamma <= o.gamma_max))
        bad("--dgamma must be in (0, gamma-max], got " + fmt(o.dgamma));
    if (o.steps < 0) bad("--steps must be >= 0");
    if (!(o.gain > 0.0 && o.gain <= 1.0)) bad("--gain must be in (0, 1], got " + fmt(o.gain));
    if (!(o.max_rate_factor > 0.0)) bad("max_rate_factor must be > 0");

    ShearScene s;
    s.density = packing.mass(0) / (M_PI * packing.radius(0) * packing.radius(0));
    s.lammps_data = assembly::to_lammps_data(packing, s.density);
    // The disks as the data file has them (by id, wrapped into the cell; 17 digits round-trip
    // exactly). Not via assembly::from_lammps_data, which cannot read the "N atoms" header line
    // that to_lammps_data writes (see README: core issues).
    s.disks.resize(packing.size());
    for (std::size_t i = 0; i < packing.size(); ++i) {
        const dem::Vec2 x = packing.position(i);
        s.disks[packing.ids()[i]] = {x.x, x.y, packing.radius(i)};
    }
    s.cell = dem::Cell(packing.cell().l1(), packing.cell().l2(),
                       packing.cell().offset() / packing.cell().l2());
    for (const auto& d : s.disks) s.total_mass += s.density * M_PI * d.r * d.r;

    s.law = packing.contact_law();
    s.law.kt = s.law.kn;
    s.law.friction = 0.5;
    const double meff_d50 = s.density * M_PI * 0.25 / 2.0;
    s.law.normal_damping = o.gamma_n >= 0.0 ? o.gamma_n : std::sqrt(s.law.kn / meff_d50);
    s.law.lammps_conventions = true;
    s.dt = packing.dt();
    s.skin = packing.numerics().skin;
    s.p0 = 1.0;
    s.shear_rate = o.shear_rate;
    s.gain = o.gain;
    s.max_rate = o.max_rate_factor * o.shear_rate;
    const double strain_per_step = o.shear_rate * s.dt;
    s.sample_every = std::max<std::int64_t>(1, std::llround(o.dgamma / strain_per_step));
    s.steps = o.steps > 0
                  ? o.steps
                  : s.sample_every * std::max<std::int64_t>(
                                         1, std::llround(o.gamma_max / strain_per_step /
                                                         static_cast<double>(s.sample_every)));
    s.stiffness22 = initial_stiffness22(s);
    return s;
}

CodeRun run_demlab(const ShearScene& s, int threads) {
    dem::Simulation sim(s.disks, s.cell, s.law, {s.dt, 0.0, s.skin, threads}, s.density);
    dem::CellControl& c = sim.control();
    c.isotropic = false;
    c.mode11 = dem::AxisMode::fixed;
    c.mode22 = dem::AxisMode::stress;
    c.target22 = -s.p0;
    c.shear_mode = dem::AxisMode::rate;
    c.shear_rate = s.shear_rate;
    c.gain = s.gain;
    c.max_rate = s.max_rate;

    CodeRun out;
    auto sample = [&](std::int64_t step) {
        const dem::Stress& st = sim.contact_stress();
        out.samples.push_back({step, s.shear_rate * s.dt * static_cast<double>(step), st.s12 / s.p0,
                               st.s21 / s.p0, st.s22 / s.p0, sim.cell().l2()});
    };
    const double cpu0 = process_cpu_seconds();
    const auto t0 = std::chrono::steady_clock::now();
    // The stress of step n's force evaluation belongs to the positions after n steps; LAMMPS'
    // thermo at step n reports the same evaluation. Hence one step before the first sample.
    sim.run(1);
    sample(0);
    for (std::int64_t done = 0; done < s.steps;) {
        const std::int64_t n = std::min(s.sample_every, s.steps - done);
        sim.run(n);
        done += n;
        sample(done);
    }
    out.loop_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.cpu_s = process_cpu_seconds() - cpu0;
    out.process_wall_s = out.loop_s;
    out.process_cpu_s = out.cpu_s;
    out.steps = s.steps;
    return out;
}

std::string lammps_shear_input(const ShearScene& s, const std::string& data_file) {
    const double l0 = s.cell.l2();
    const std::string dt = fmt(s.dt), rate = fmt(s.shear_rate);
    std::ostringstream in;
    in << "# demlab cross-check scene (generated by lammps_compare; see bench/lammps/README.md)\n"
       << "units lj\ndimension 2\natom_style sphere\nboundary p p p\n"
       << "atom_modify map array\ncomm_modify vel yes\n"
       << "read_data " << data_file
       << "\n"
       // read_data gives sphere masses 4/3 pi r^3 rho even in 2D; the file's per-atom density makes
       // that the disk mass. Printed so that the caller can check it against demlab.
       << "variable mtot equal mass(all)\nprint \"DEMLAB total_mass ${mtot}\"\n"
       << "neighbor " << fmt(s.skin) << " bin\nneigh_modify delay 0 every 1 check yes\n"
       << "pair_style gran/hooke/history " << fmt(s.law.kn) << ' ' << fmt(s.law.kt) << ' '
       << fmt(s.law.normal_damping) << " 0.0 " << fmt(s.law.friction) << " 0\n"
       << "pair_coeff * *\n"
       << "timestep " << dt << "\n"
       << "fix integrate all nve/sphere disc\nfix plane all enforce2d\n"
       << "compute p all pressure NULL virial\n"
       // The servo needs pyy every step; fix ave/time makes LAMMPS tally the virial every step and
       // is defined before fix deform so that its end-of-step value is current when deform runs.
       << "fix pyy all ave/time 1 1 1 c_p[2]\n"
       // demlab's servo: strain rate = gain (sigma* - sigma22) / (K22 dt), capped; with LAMMPS'
       // sign, sigma* - sigma22 = pyy - p0.
       << "variable sraw equal " << fmt(s.gain) << "*(f_pyy-" << fmt(s.p0) << ")/("
       << fmt(s.stiffness22) << "*" << dt
       << ")\n"
       // clamp with comparisons (this LAMMPS has no two-argument min/max)
       << "variable srate equal v_sraw*(abs(v_sraw)<=" << fmt(s.max_rate) << ")+" << fmt(s.max_rate)
       << "*((v_sraw>" << fmt(s.max_rate) << ")-(v_sraw<-" << fmt(s.max_rate) << "))\n"
       << "variable lynew equal ly*(1.0+v_srate*" << dt << ")\n"
       << "variable dly equal v_lynew-" << fmt(l0) << "\n"
       << "variable vly equal ly*v_srate\n"
       // Shear: tilt rate = rate * (initial l2). (A `variable` tilt could follow demlab's A l2
       // exactly, but LAMMPS leaves its h_rate at zero for steps 0 and 1 then, so the ghosts
       // across the seam get the wrong velocity and the dashpots there give the packing a kick.)
       << "fix box all deform 1 y variable v_dly v_vly xy erate " << rate
       << " remap v\n"
       // demlab starts at rest in the affine field v1 = rate x2 (fluctuations zero).
       << "velocity all ramp vx 0.0 " << fmt(s.shear_rate * l0) << " y 0.0 " << fmt(l0)
       << " sum no units box\n"
       << "thermo_style custom step c_p[4] c_p[2] c_p[1] ly xy\n"
       << "thermo_modify norm no format float %.15g\n"
       << "thermo " << s.sample_every << "\n"
       << "run " << s.steps << "\n";
    return in.str();
}

CodeRun run_lammps(const ShearScene& s, const std::filesystem::path& lmp,
                   const std::filesystem::path& workdir) {
    std::filesystem::create_directories(workdir);
    {
        std::ofstream(workdir / "scene.data") << s.lammps_data;
        std::ofstream(workdir / "in.shear") << lammps_shear_input(s, "scene.data");
    }
    std::filesystem::remove(workdir / "log.shear");
    std::filesystem::remove(workdir / "screen.txt");
    const ChildResult child = run_child(
        {lmp.string(), "-in", "in.shear", "-log", "log.shear", "-screen", "none", "-nocite"},
        workdir, workdir / "screen.txt", {"OMP_NUM_THREADS=1"});
    const std::string log_path = (workdir / "log.shear").string();
    if (!std::filesystem::exists(log_path))
        throw std::runtime_error("LAMMPS wrote no log (exit code " +
                                 std::to_string(child.exit_code) + "); see " +
                                 (workdir / "screen.txt").string());
    const LammpsLog log = parse_lammps_log(read_text_file(log_path));
    if (child.exit_code != 0)
        throw std::runtime_error("LAMMPS exited with code " + std::to_string(child.exit_code));
    const auto m = log.values.find("total_mass");
    if (m == log.values.end() || std::abs(m->second - s.total_mass) > 1e-6 * s.total_mass)
        throw std::runtime_error("LAMMPS total mass " +
                                 (m == log.values.end() ? std::string("missing") : fmt(m->second)) +
                                 " differs from demlab's " + fmt(s.total_mass) +
                                 " (2D mass convention of the data file)");
    const std::size_t cs = log.column("Step"), cxy = log.column("c_p[4]"),
                      cyy = log.column("c_p[2]"), cly = log.column("Ly");
    CodeRun out;
    for (const auto& r : log.rows) {
        const auto step = static_cast<std::int64_t>(std::llround(r[cs]));
        out.samples.push_back({step, s.shear_rate * s.dt * static_cast<double>(step),
                               -r[cxy] / s.p0, -r[cxy] / s.p0, -r[cyy] / s.p0, r[cly]});
    }
    out.loop_s = log.loop_seconds;
    out.cpu_s = log.cpu_percent > 0.0 ? log.loop_seconds * log.cpu_percent / 100.0 : child.cpu_s;
    out.process_wall_s = child.wall_s;
    out.process_cpu_s = child.cpu_s;
    const auto section = [&](const char* name) {
        const auto it = log.section_seconds.find(name);
        return it == log.section_seconds.end() ? 0.0 : it->second;
    };
    out.pair_s = section("Pair");
    out.modify_s = section("Modify");
    out.steps = log.loop_steps;
    return out;
}

Agreement compare_runs(const CodeRun& d, const CodeRun& l, double gamma_max) {
    std::map<std::int64_t, const Sample*> by_step;
    for (const auto& x : l.samples) by_step[x.step] = &x;
    Agreement a;
    for (const auto& x : d.samples) {
        // Step 0 is left out: demlab's first force evaluation uses the velocities of the half step
        // before the start (at rest, no affine field yet), LAMMPS' the affine ramp already.
        if (x.step == 0 || x.gamma > gamma_max * (1.0 + 1e-9)) continue;
        const auto it = by_step.find(x.step);
        if (it == by_step.end()) continue;
        const Sample& y = *it->second;
        ++a.samples;
        a.peak_s12 = std::max(a.peak_s12, std::abs(x.s12));
        a.max_diff_s12 = std::max(a.max_diff_s12, std::abs(x.s12 - y.s12));
        a.max_diff_s22 = std::max(a.max_diff_s22, std::abs(x.s22 - y.s22));
        a.max_asym = std::max(a.max_asym, std::abs(x.s21 - x.s12));
        a.servo_demlab = std::max(a.servo_demlab, std::abs(x.s22 + 1.0));
        a.servo_lammps = std::max(a.servo_lammps, std::abs(y.s22 + 1.0));
    }
    return a;
}

}  // namespace demlab::crosscheck
