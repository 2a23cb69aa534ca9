#pragma once
// The arithmetic of the contact force loop over a batch of listed pairs held as arrays
// (structure of arrays), so that it vectorises. The pair pass (forces.cpp) gathers each pair's
// geometry and kinematics into a batch, calls the kernel, then adds the results onto the
// particles in the fixed row order. The kernel is compiled once per instruction set
// (pair_kernel_<isa>.cpp) from one source (pair_kernel_impl.hpp) and picked at run time:
// a portable binary uses AVX2 or AVX-512 where the CPU has them. Every lane does the operations
// of the scalar code in the same order, without contraction into FMA, and IEEE +,-,*,/,sqrt,
// min and max are exactly rounded: every instruction set gives the same bits (tested).

#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>

namespace demlab::dem::kernel {

struct LawConstants {
    double kn, kt, mu, dt, zeta;
};

/// Affine velocity gradient of the cell (v1 = l11 x1 + l12 x2, v2 = l22 x2).
struct Gradient {
    double l11, l12, l22;
};

/// One batch of n listed pairs (i, j). Inputs are per pair: branch vector x_j - x_i, radii,
/// fluctuation velocity difference v_j - v_i, spins, and (damped laws only) 1/m_i + 1/m_j.
/// `ft` is the tangential history on i: read, then overwritten with the new value.
struct PairBatch {
    std::size_t n = 0;
    const double *dx, *dy, *ri, *rj, *dvx, *dvy, *wi, *wj, *inv_mass_sum;
    double* ft;
    // Outputs: force on i, torques on i and j, 1/0 contact mask, 1/0 at the Coulomb limit.
    double *fx, *fy, *ti, *tj, *on, *slide;
    // Outputs for kt != kn only: per-pair affine stiffness terms of the servo.
    double *k11, *k22, *k21, *kiso;
};

/// One block of particles for the integration step (leap-frog with Cundall local damping).
/// `kin` is the particles' hot record, kKinStride doubles each: sx, sy, vx, vy, w, r, inv_m, inv_i.
/// fx, fy, tq: the contact force and torque in, the net force (with body force) out.
struct ParticleBatch {
    std::size_t n = 0;
    double* kin;
    double *fx, *fy, *tq;
    const double *bx, *by;  // body forces, or null
    double* touching;  // with body forces: 1 where the step's contact force is non-zero, else 0
    double* theta;
    const double *s0x, *s0y;  // reduced coordinates at the last neighbour rebuild
    double* disp2;            // scratch of n: squared displacements since the rebuild
};
constexpr std::size_t kKinStride = 8;

/// Step constants: dt, damping coefficient, and the cell after this step (lengths, offset).
struct StepConstants {
    double dt, lambda, l1, l2, offset;
};

/// The two largest squared displacements since the rebuild among a batch's particles (second is
/// the largest among the others; equal to largest where two particles tie).
struct DisplacementPeaks {
    double largest = 0.0, second = 0.0;
};

/// Advances the batch one step; returns its displacement peaks.
using IntegrateFn = DisplacementPeaks (*)(const StepConstants&, const ParticleBatch&);

/// The body-force controller's node sums (METHOD §1.3): m nodes at heights (j + 0.5) / m of the
/// periodic cell, each particle shared between the node below it, j0, and the one above,
/// j0 + 1 (mod m), by linear hat weights 1 - w and w.
struct NodeSums {
    double m = 0.0, mu = 0.0, m_touching = 0.0, mv = 0.0;  // mass, mass u1; the same over touching
    double mf = 0.0;  // the x1 force (contacts) over touching, when the batch has forces
};

/// One particle block, read where the simulation keeps it: `kin` (kKinStride doubles a particle:
/// reduced sx, sy, then vx), image counters, reference positions, masses and touching flags (1/0;
/// null: every particle counts). The fluctuation displacement is
/// u1 = l1 (sx + imx) + offset (sy + imy) - (f11 refx + f12 refy), the cell's map hoisted.
struct HatBatch {
    std::size_t n = 0;
    int nodes = 0;
    const double* kin;
    const std::int32_t *imx, *imy;
    const double *refx, *refy, *mass, *touching;
    double l1, offset, f11, f12;
    const double* fx;    // the x1 contact forces of this step (null: mf is not summed)
    double *u, *v;       // scratch of n: u1 and the velocity vx
    std::int32_t* node;  // out: j0 per particle
    double* weight;      // out: w per particle
    NodeSums* sums;      // `nodes` entries; the block's sums are added to [lo, hi]
};
struct NodeRange {
    int lo, hi;  // nodes the block reached (hi < lo: none)
};
/// The same bits on every instruction set, and for a given block whatever the thread count.
using HatSumFn = NodeRange (*)(const HatBatch&);

enum class LawVariant { plain = 0, damped = 1, lammps = 2, lammps_damped = 3 };
constexpr int kLawVariants = 4;

using KernelFn = void (*)(const LawConstants&, const Gradient&, const PairBatch&);

/// The kernels of one instruction set: [law variant][kt == kn ? 1 : 0][mu == 0 ? 1 : 0].
struct IsaKernels {
    const char* isa;
    KernelFn fn[kLawVariants][2][2];
    IntegrateFn integrate[2][2];  ///< [damped][body forces]
    HatSumFn hat_sums[2][2];      ///< [with touching flags][with forces]
};

/// The instruction sets this CPU can run, most capable first. Never empty (baseline x86-64).
std::span<const IsaKernels> available_kernels();

/// The kernels of the instruction set called `name`; throws std::invalid_argument naming
/// DEMLAB_ISA and the allowed names when this CPU has no such set.
const IsaKernels& kernels_named(std::string_view name);

/// The kernels in use: the most capable available, unless DEMLAB_ISA names another
/// (generic, avx2, avx512). An unknown or unavailable name throws std::invalid_argument.
const IsaKernels& selected_kernels();

LawVariant law_variant(bool damped, bool lammps);

}  // namespace demlab::dem::kernel
