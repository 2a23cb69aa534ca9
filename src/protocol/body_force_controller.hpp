#pragma once
// Body-force constraint of Series II–IV (METHOD §1.3, algorithm A): horizontal body forces make the
// *mean* horizontal displacement follow U1(x2) = A x2 + B cos(2 pi n s - phi), s = x2 / l2, while
// each particle stays free to fluctuate. The A x2 part is carried by the cell shear, so the
// controller works on the displacement relative to it.
//
// Each update: mass-weighted means of u1 (every particle) and of the fluctuation velocity (the
// particles in contact) at M nodes in s (linear hat weights, spacing ~1 D50, so every wavelength
// longer than ~2 D50 is held and neither shear bands nor microbands can form), compared with the
// hat mean of the target (measure/bin_average.hpp). The forces act on the particles in contact
// (a rattler gets none) as b = m sum_j w_j a_j, with the nodes' mass-weighted mean command
// removed so that the net force is zero. Two laws set the node commands a_j:
//
//  projection (default): each node's mean velocity is set to the target's rate. a_j cancels the
//    node's mean contact force of this step and the node's mean velocity deviation over the
//    update, so the constrained modes move with the target and the forces do no work on the
//    motion inside a node (the constraint only removes the nodes' mean velocity deviation). The
//    displacement error that remains (particles crossing nodes, the hold between updates) is
//    relaxed over a fixed strain, tracking_strain, and its share on the imposed mode is
//    integrated (critically damped with the relaxation): the correction slows with the loading,
//    so its dynamic part does not grow as the loading slows. But the relaxation time never
//    exceeds tracking_time inertial times (3: the default's time at I = 3.3e-5): a packing under
//    load creeps away from the profile at a rate of its own, not the loading's, so a correction
//    that slowed without bound held the nodes ever more loosely (their worst error doubled from
//    I = 1e-4 to 1e-5) and Series III's stress wave fell without a limit. A tighter bound (one
//    inertial time) feeds the nodes' particle-scale error back as motion at every rate: Series
//    II's kinetic energy then stopped falling with the rate (17 times Series I's at I = 1e-5).
//    With the bound at 3 both series' stresses settle as the rate falls and the kinetic energy
//    falls with it (docs/physics.md). The force is then the slab equilibrium
//    b = -d(sigma21)/dx2 that the imposed profile needs, and the particle-scale fluctuation of
//    the contact forces.
//  pid (the first design, kept to compare): a = wc^2 e + 2 zeta wc de/dt + wi wc^2 int e dt with
//    wc fixed in contact times. Its bandwidth does not follow the loading, so it feeds the nodal
//    means' particle-scale noise back as force at every rate: on 1,000 disks its fluctuation
//    kinetic energy has a floor ~2000x Series I's at I = 1e-5 and peak sigma21 falls with the rate
//    (docs/physics.md, the controller).

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "dem/pair_kernel.hpp"
#include "dem/simulation.hpp"

namespace demlab::protocol {

enum class ControlLaw { projection, pid };

struct ControllerParams {
    ControlLaw law = ControlLaw::projection;
    double node_spacing = 1.0;  ///< D50, >= 0.25
    /// projection: strain over which a node's displacement error is relaxed (dimensionless).
    double tracking_strain = 1e-4;
    /// projection: the longest relaxation time, in inertial times D50 sqrt(rho / p0).
    double tracking_time = 3.0;
    double omega_c = 0.5;     ///< pid: angular frequency in units of 1/t_c, t_c = sqrt(m_D50 / kn)
    double zeta = 0.8;        ///< pid: damping ratio
    double integral = 0.5;    ///< pid: integral gain as a fraction of omega_c
    int update_interval = 1;  ///< steps between updates; the forces are held in between
};

class BodyForceController {
  public:
    /// t_c: sqrt(m_D50 / kn) of the run, sets the time scale of the pid gains; inertial_time:
    /// D50 sqrt(rho / p0), the unit of tracking_time; strain_rate: the loading's driving rate
    /// (1/time). The projection's relaxation time is min(tracking_strain / strain_rate,
    /// tracking_time * inertial_time).
    BodyForceController(const ControllerParams& params, double t_c, double inertial_time, double l2,
                        double strain_rate);

    /// The projection's relaxation time of a node's displacement error (time).
    double relaxation_time() const { return 1.0 / relax_rate_; }

    /// Target profile: fluctuation part B cos(2 pi n s - phi) and its rate dB/dt.
    void set_profile(int n, double phi);
    /// Computes and writes the body forces of this step into sim (enables them on first use).
    void apply(dem::Simulation& sim, double B, double B_rate);

    /// Worst |hat mean of the target − hat mean of u1| over the nodes (D50), from the particle
    /// field as it is now (the constraint's own RVE scale; apply() sees it before the step).
    double node_tracking_error(const dem::Simulation& sim, double B) const;

    /// Worst node error |e_j| of the last application (D50).
    double max_node_error() const { return max_error_; }
    /// Sum of the body forces applied (zero up to round-off by construction).
    double net_force() const { return net_force_; }
    int nodes() const { return static_cast<int>(integral_.size()); }

    std::vector<double> save() const;
    void restore(std::span<const double> state);

  private:
    /// Hat-weighted sums at one node: mass and mass u1 over every particle, mass and mass v1 over
    /// those in contact (sim.touching()).
    using NodeSums = dem::kernel::NodeSums;
    /// One particle block's share (dem::Simulation::particle_blocks): its node sums over the
    /// nodes [lo, hi] it reached (a block is a horizontal strip, so a few nodes; the others stay
    /// zero), and its part of the force sums. Summed over the blocks in block order, the results
    /// do not depend on the thread count.
    struct BlockPart {
        std::vector<NodeSums> node;  // all nodes, zero outside [lo, hi]
        int lo = 0, hi = -1;
        double net_force = 0.0;
    };

    /// The node sums and the means of u1 and v1, each block on the simulation's threads (with
    /// forces: also the nodes' contact force sums).
    void accumulate(const dem::Simulation& sim, bool with_forces = false) const;
    /// The node commands of each law from the sums of accumulate(), before the mean is removed.
    void pid_commands(double B, double B_rate, double hold);
    void projection_commands(double B, double B_rate, double hold);
    void integrate_modal_error(double B, double hold);
    /// Writes b = m sum_j w_j a_j on every particle in contact, net force zero.
    void distribute(dem::Simulation& sim);

    ControllerParams params_;
    double omega_ = 0.0;       // 1/time
    double relax_rate_ = 0.0;  // 1/time: the projection's displacement relaxation
    double dt_ = 0.0;          // the step of the last update
    int n_ = 0;
    double phi_ = 0.0;
    std::vector<double> integral_;  // int e dt per node (pid; zero under the projection)
    /// Per node, the hat mean of cos(2 pi n s - phi) at the node: the set point per unit B.
    std::vector<double> shape_;
    /// Per node, the hat mean of sin(2 pi n s - phi): with shape_, the modal integral's basis.
    std::vector<double> sin_;
    /// projection: the time integral of the node errors' cos and sin components on the mode.
    std::array<double, 2> modal_{};
    std::vector<double> accel_;
    // Scratch of accumulate(), refilled by every apply() and measurement (not state): node sums,
    // the blocks' shares, each particle's lower node and weight, the packing's means.
    mutable std::vector<NodeSums> sums_;
    mutable std::vector<BlockPart> parts_;
    mutable std::vector<std::int32_t> node_of_;
    mutable std::vector<double> weight_;
    mutable double mean_u_ = 0.0, mean_v_ = 0.0;
    double max_error_ = 0.0;
    double net_force_ = 0.0;
};

}  // namespace demlab::protocol
