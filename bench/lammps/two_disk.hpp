#pragma once
// Head-on collision of two equal disks in both codes: restitution and contact duration of the
// linear spring-dashpot in LAMMPS conventions, against each other and against the analytic
// damped oscillator (the normal force is not clipped at zero, so contact ends when the overlap
// does: t_c = pi / omega_d, e = exp(-gamma_n t_c / 2), omega_d^2 = kn / m_eff - gamma_n^2 / 4).
// An optional tangential velocity makes the impact oblique (friction 0.5, kt = kn): the spins after
// it depend on the moment of inertia (disc: m r^2 / 2) and on the tangential spring.
#include <cstdint>
#include <filesystem>

namespace demlab::crosscheck {

struct CollisionParams {
    double radius = 0.5;
    double density = 1.0;
    double kn = 1000.0;
    double gamma_n = 20.0;  ///< 1/time
    double speed = 0.1;     ///< approach speed (relative), D50 per time
    /// Relative tangential speed (oblique impact): disk 1 moves +y/2, disk 2 -y/2. With friction
    /// this spins both disks, which tests the moment of inertia and the tangential spring.
    double tangential_speed = 0.0;
    double gap = 0.01;          ///< initial surface gap
    double dt_fraction = 0.02;  ///< dt = fraction * sqrt(m / kn), m the mass of one disk
};

struct CollisionResult {
    double restitution = 0.0;   ///< -(relative normal velocity after) / (before)
    double contact_time = 0.0;  ///< steps with a non-zero contact stress, times dt
    std::int64_t contact_steps = 0;
    double dt = 0.0;
    double spin = 0.0;        ///< of each disk after the impact (both get the same)
    double tangential = 0.0;  ///< -(relative tangential velocity after) / (before), or 0
};

double collision_dt(const CollisionParams& p);
CollisionResult collide_theory(const CollisionParams& p);
CollisionResult collide_demlab(const CollisionParams& p);
/// Runs `lmp` in `workdir`; throws std::runtime_error with LAMMPS' message if it fails.
CollisionResult collide_lammps(const CollisionParams& p, const std::filesystem::path& lmp,
                               const std::filesystem::path& workdir);

}  // namespace demlab::crosscheck
