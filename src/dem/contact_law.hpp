#pragma once
// Linear spring–Coulomb contact between disks: the paper's law (kn, kt = kn, mu = 0.5) plus an
// optional viscous normal dashpot so that runs can be compared like with like against LAMMPS
// `pair_style gran/hooke/history`. One value type: its parameters, the energy its springs store,
// the time step it allows, and the fields a checkpoint keeps. Its state per contact is the
// tangential spring force (Simulation's pair history), which the pair kernel
// (pair_kernel_impl.hpp) advances; the kernel is the law's force evaluation.

#include <algorithm>
#include <cmath>

namespace demlab::dem {

struct ContactLaw {
    double kn = 1000.0;     ///< normal stiffness (force per unit thickness per overlap), > 0
    double kt = 1000.0;     ///< tangential stiffness, > 0
    double friction = 0.5;  ///< Coulomb coefficient mu >= 0 (|Ft| <= mu Fn)
    /// Normal dashpot. Default conventions: a fraction z of critical, c = 2 z sqrt(kn m_eff), 0..1.
    /// LAMMPS conventions: gamma_n (1/time), c = gamma_n m_eff, as in gran/hooke/history.
    double normal_damping = 0.0;
    /// LAMMPS gran/hooke/history conventions: the normal force includes the dashpot and is not
    /// clipped at zero, the Coulomb cap is mu |Fn| with that force, and normal_damping is gamma_n.
    /// Off: Fn >= 0 and the cap uses the elastic part only (no friction gain from approach speed).
    bool lammps_conventions = false;

    bool operator==(const ContactLaw&) const = default;

    /// Energy of the normal spring at this overlap, and of the tangential spring carrying ft.
    double normal_energy(double overlap) const { return 0.5 * kn * overlap * overlap; }
    double tangential_energy(double ft) const { return 0.5 * ft * ft / kt; }

    /// The contact time sqrt(m / k) of the stiffer spring on mass m: time steps are fractions of
    /// it.
    double contact_time(double m) const { return std::sqrt(m / std::max(kn, kt)); }
    /// The largest stable central-difference step for the lightest mass m_min: the stiffest mode
    /// of a contact (normal 2 kn / m, or the tangential-rotational mode 6 kt / m of two disks).
    double critical_time_step(double m_min) const {
        const double omega2 = std::max(2.0 * kn, 6.0 * kt) / m_min;
        return 2.0 / std::sqrt(omega2);
    }

    /// Calls visit on each parameter, in the order checkpoints store them: a checkpoint writes
    /// and reads the law through this one list.
    template <class Law, class Visit>
    static void for_each_field(Law& law, Visit&& visit) {
        visit(law.kn);
        visit(law.kt);
        visit(law.friction);
        visit(law.normal_damping);
        visit(law.lammps_conventions);
    }
};

}  // namespace demlab::dem
