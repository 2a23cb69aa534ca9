#pragma once
// Linear spring–Coulomb contact between disks: the paper's law (kn, kt = kn, mu = 0.5) plus an
// optional viscous normal dashpot so that runs can be compared like with like against LAMMPS
// `pair_style gran/hooke/history`.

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
};

}  // namespace demlab::dem
