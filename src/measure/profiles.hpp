#pragma once
// Per-slice profiles across the height of the cell: mean displacements, local shear stress by
// Bagi's particle (strip) form and by tractions across the slice boundaries, body forces,
// rotations. Slices are bands of the normalised height s = x2/l2, so they follow dilation.

#include <vector>

#include "dem/simulation.hpp"

namespace demlab::measure {

struct SliceProfiles {
    int slices = 0;
    double l1 = 0.0, l2 = 0.0;
    std::vector<double> centre;    ///< slice centre height (D50)
    std::vector<double> count;     ///< particles in the slice (by centroid)
    std::vector<double> u1, u2;    ///< mass-weighted mean displacement from the reference (D50)
    std::vector<double> u1_fluct;  ///< same, relative to the cell's affine map (D50)
    /// Vertical strain du2/dx2 at each slice: the cell's own, 1 - l2_ref / l2, plus the central
    /// difference of the slices' mean u2 about the cell's affine map. That field is periodic, so
    /// the slices at the seam read like the others (the total u2 jumps there by l2 - l2_ref).
    std::vector<double> dilation;
    /// Bagi's particle form over the strip: (1/(l1 H)) sum_{p in strip} sum_c (x^c_2 - x^p_2)
    /// f^pc_1.
    std::vector<double> sigma21_strip;
    /// Traction t1 across the lower boundary of each slice: (1/l1) sum of the forces on the
    /// particle below from the particle above, over contacts whose branch vector crosses the line.
    std::vector<double> sigma21_surface;
    std::vector<double> body_force;     ///< sum of b1 over the slice / (l1 H): force per area
    std::vector<double> net_force;      ///< sum of net forces (m a) / (l1 H)
    std::vector<double> rotation_mean;  ///< mean particle rotation from the reference (rad, ccw +)
    std::vector<double> rotation_std;   ///< spread of particle rotations
    std::vector<double> spin_std;       ///< spread of particle spins (rad/time)
    std::vector<double> spin_mean;
    /// Slab balance t(h_{k+1}) - t(h_k) - (1/l1)(sum F_net - sum b) for each slice: an identity of
    /// the force bookkeeping that is zero to round-off (in static equilibrium sum F_net -> 0 too).
    double slab_residual_max = 0.0;
};

SliceProfiles measure_slices(const dem::Simulation& sim, int slices);

/// The displacement part of measure_slices alone (centre, count, u1_fluct, to the bit), without
/// the contact pass: the constraint's tracking error at every time-series row needs no more.
struct SliceFluctuations {
    int slices = 0;
    double l2 = 0.0;
    std::vector<double> centre, count, u1_fluct;
};
SliceFluctuations measure_slice_fluctuations(const dem::Simulation& sim, int slices);

}  // namespace demlab::measure
