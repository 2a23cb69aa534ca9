#pragma once
// Body-force constraint of Series II–IV (METHOD §1.3, algorithm A): horizontal body forces make the
// *mean* horizontal displacement follow U1(x2) = A x2 + B cos(2 pi n s - phi), s = x2 / l2, while
// each particle stays free to fluctuate. The A x2 part is carried by the cell shear, so the
// controller works on the displacement relative to it.
//
// Each step: mass-weighted means of u1 (every particle) and of the fluctuation velocity (the
// particles in contact) at M nodes in s (linear hat weights, spacing ~1 D50, so every wavelength
// longer than ~2 D50 is held and neither shear bands nor microbands can form), compared with the
// hat mean of the target (measure/bin_average.hpp); a PID command per node
// a = wc^2 e + 2 zeta wc de/dt + wi wc^2 int e dt; particle force b = m sum_j w_j a_j on each
// particle in contact (a rattler gets none), minus its mass-weighted mean over them so that the
// net force is zero.

#include <cstdint>
#include <span>
#include <vector>

#include "dem/pair_kernel.hpp"
#include "dem/simulation.hpp"

namespace demlab::protocol {

struct ControllerParams {
    double node_spacing = 1.0;  ///< D50, >= 0.25
    double omega_c = 0.5;       ///< angular frequency in units of 1/t_c, t_c = sqrt(m_D50 / kn)
    double zeta = 0.8;          ///< damping ratio
    double integral = 0.5;      ///< integral gain as a fraction of omega_c
    int update_interval = 1;    ///< steps between updates; the forces are held in between
};

class BodyForceController {
public:
    /// t_c: sqrt(m_D50 / kn) of the run, sets the time scale of the gains.
    BodyForceController(const ControllerParams& params, double t_c, double l2);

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

    /// The node sums and the means of u1 and v1, each block on the simulation's threads.
    void accumulate(const dem::Simulation& sim) const;
    void accumulate_block(const dem::Simulation& sim, std::size_t block) const;

    ControllerParams params_;
    double omega_ = 0.0;  // 1/time
    int n_ = 0;
    double phi_ = 0.0;
    std::vector<double> integral_;  // int e dt per node
    /// Per node, the hat mean of cos(2 pi n s - phi) at the node: the set point per unit B.
    std::vector<double> shape_;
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
