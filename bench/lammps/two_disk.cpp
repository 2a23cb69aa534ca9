#include "two_disk.hpp"

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "assembly/io.hpp"
#include "dem/simulation.hpp"
#include "lammps_log.hpp"
#include "subprocess.hpp"

namespace demlab::crosscheck {

namespace {
constexpr double kBox = 10.0;

double disk_mass(const CollisionParams& p) { return p.density * M_PI * p.radius * p.radius; }

// Steps enough for the approach, the contact and a margin.
std::int64_t collision_steps(const CollisionParams& p) {
    const CollisionResult t = collide_theory(p);
    return static_cast<std::int64_t>(std::ceil((p.gap / p.speed + 2.0 * t.contact_time) / t.dt));
}

dem::Simulation make_pair(const CollisionParams& p) {
    const double c = 0.5 * kBox, h = p.radius + 0.5 * p.gap;
    const std::vector<dem::Disk> disks{{c - h, c, p.radius}, {c + h, c, p.radius}};
    const dem::ContactLaw law{p.kn, p.kn, 0.5, p.gamma_n, true};
    dem::Simulation sim(disks, dem::Cell(kBox, kBox), law, {collision_dt(p), 0.0, 0.1, 1},
                        p.density);
    dem::CellControl& ctl = sim.control();
    ctl.mode11 = dem::AxisMode::fixed;
    ctl.mode22 = dem::AxisMode::fixed;
    ctl.shear_mode = dem::AxisMode::rate;
    ctl.shear_rate = 0.0;
    return sim;
}

std::string fmt(double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
}
}  // namespace

double collision_dt(const CollisionParams& p) {
    if (!(p.radius > 0.0 && p.density > 0.0 && p.kn > 0.0 && p.gamma_n >= 0.0 && p.speed > 0.0 &&
          p.gap > 0.0 && p.dt_fraction > 0.0 && p.dt_fraction < 0.5))
        throw std::invalid_argument(
            "collision: radius, density, kn, speed, gap > 0, gamma_n >= 0, dt_fraction in (0, "
            "0.5)");
    return p.dt_fraction * std::sqrt(disk_mass(p) / p.kn);
}

CollisionResult collide_theory(const CollisionParams& p) {
    const double meff = 0.5 * disk_mass(p);
    const double wd2 = p.kn / meff - 0.25 * p.gamma_n * p.gamma_n;
    if (!(wd2 > 0.0)) throw std::invalid_argument("collision: gamma_n at or above critical");
    CollisionResult r;
    r.dt = collision_dt(p);
    r.contact_time = M_PI / std::sqrt(wd2);
    r.restitution = std::exp(-0.5 * p.gamma_n * r.contact_time);
    r.contact_steps = std::llround(r.contact_time / r.dt);
    return r;
}

CollisionResult collide_demlab(const CollisionParams& p) {
    dem::Simulation sim = make_pair(p);
    sim.set_velocity(0, {0.5 * p.speed, 0.5 * p.tangential_speed}, 0.0);
    sim.set_velocity(1, {-0.5 * p.speed, -0.5 * p.tangential_speed}, 0.0);
    CollisionResult r;
    r.dt = sim.dt();
    const std::int64_t n = collision_steps(p);
    for (std::int64_t s = 0; s <= n; ++s) {
        sim.step();
        if (sim.contact_stress().s11 != 0.0) ++r.contact_steps;
    }
    const std::size_t left = sim.ids()[0] == 0 ? 0 : 1;
    const double rel = sim.velocity(1 - left).x - sim.velocity(left).x;
    r.restitution = rel / p.speed;
    r.spin = sim.spin(left);
    if (p.tangential_speed != 0.0)
        r.tangential = -(sim.velocity(left).y - sim.velocity(1 - left).y) / p.tangential_speed;
    r.contact_time = static_cast<double>(r.contact_steps) * r.dt;
    return r;
}

CollisionResult collide_lammps(const CollisionParams& p, const std::filesystem::path& lmp,
                               const std::filesystem::path& workdir) {
    std::filesystem::create_directories(workdir);
    const dem::Simulation sim = make_pair(p);
    const double dt = sim.dt();
    {
        std::ofstream(workdir / "pair.data") << assembly::to_lammps_data(sim, p.density);
        std::ofstream in(workdir / "in.pair");
        in << "units lj\ndimension 2\natom_style sphere\nboundary p p p\natom_modify map array\n"
           << "comm_modify vel yes\nread_data pair.data\n"
           << "neighbor 0.1 bin\nneigh_modify delay 0 every 1 check yes\n"
           << "pair_style gran/hooke/history " << fmt(p.kn) << ' ' << fmt(p.kn) << ' '
           << fmt(p.gamma_n) << " 0.0 0.5 0\npair_coeff * *\n"
           << "timestep " << fmt(dt) << "\n"
           << "fix integrate all nve/sphere disc\nfix plane all enforce2d\n"
           << "set atom 1 vx " << fmt(0.5 * p.speed) << " vy " << fmt(0.5 * p.tangential_speed)
           << "\nset atom 2 vx " << fmt(-0.5 * p.speed) << " vy " << fmt(-0.5 * p.tangential_speed)
           << "\ncompute p all pressure NULL virial\n"
           << "variable v1 equal vx[1]\nvariable v2 equal vx[2]\n"
           << "variable u1 equal vy[1]\nvariable u2 equal vy[2]\n"
           // omega is not an atom value a variable can name; both disks spin alike, so sum / 2
           << "compute om all property/atom omegaz\ncompute spin all reduce sum c_om\n"
           << "thermo_style custom step c_p[1] v_v1 v_v2 v_u1 v_u2 c_spin\n"
           << "thermo_modify norm no format float %.15g\nthermo 1\n"
           << "run " << collision_steps(p) << "\n";
    }
    std::filesystem::remove(workdir / "log.pair");
    const ChildResult child = run_child(
        {lmp.string(), "-in", "in.pair", "-log", "log.pair", "-screen", "none", "-nocite"}, workdir,
        workdir / "screen.txt", {"OMP_NUM_THREADS=1"});
    const LammpsLog log = parse_lammps_log(read_text_file((workdir / "log.pair").string()));
    if (child.exit_code != 0)
        throw std::runtime_error("LAMMPS exited with code " + std::to_string(child.exit_code));
    const std::size_t cp = log.column("c_p[1]"), c1 = log.column("v_v1"), c2 = log.column("v_v2");
    CollisionResult r;
    r.dt = dt;
    for (const auto& row : log.rows)
        if (row[cp] != 0.0) ++r.contact_steps;
    const auto& last = log.rows.back();
    r.restitution = (last[c2] - last[c1]) / p.speed;
    r.spin = 0.5 * last[log.column("c_spin")];
    if (p.tangential_speed != 0.0)
        r.tangential = -(last[log.column("v_u1")] - last[log.column("v_u2")]) / p.tangential_speed;
    r.contact_time = static_cast<double>(r.contact_steps) * dt;
    return r;
}

}  // namespace demlab::crosscheck
