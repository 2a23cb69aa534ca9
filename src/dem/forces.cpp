// The contact force loop: the hot path. One block of rows of the half neighbour list.
#include <algorithm>
#include <cmath>

#include "dem/simulation.hpp"

namespace demlab::dem {

namespace {
struct LawConstants {
    double kn, kt, mu, dt, zeta;
};

// Force of one listed pair; `on` is 1 for a contact and 0 for a pair that is only listed. The
// pair loop is branch-free: about half of the listed pairs touch, so a contact test would be a
// coin flip for the branch predictor. For a contact every operation is the one a branchy
// version would do, so results are bitwise the same; for a non-contact fn = ft = 0 exactly.
// Damped / LAMMPS variants are template flags so that the default law (undamped, elastic-only
// Coulomb cap) carries no dead operations in the inner loop.
template <bool Damped, bool Lammps>
inline void contact_force(const LawConstants& c, double on, double overlap, double vn, double vt,
                          double inv_meff_sum, double ft_old, double& fn, double& ft, bool& slide) {
    const double fn_spring = on * (c.kn * overlap);
    fn = fn_spring;
    if constexpr (Damped) {
        const double meff = 1.0 / inv_meff_sum;
        if constexpr (Lammps) {
            fn -= on * (c.zeta * meff * vn);  // LAMMPS: gamma_n per unit effective mass
        } else {
            fn -= on * (2.0 * c.zeta * std::sqrt(c.kn * meff) * vn);
        }
    }
    double cap;
    if constexpr (Lammps) {
        cap = c.mu * std::abs(fn);
    } else {
        fn = std::max(fn, 0.0);
        cap = c.mu * fn_spring;
    }
    const double trial = on * (ft_old + c.kt * vt * c.dt);
    ft = std::min(std::max(trial, -cap), cap);
    slide = (trial > cap) | (trial < -cap);
}
}  // namespace

void Simulation::pair_pass(std::size_t block) {
    const std::size_t i0 = block * 256;
    const std::size_t i1 = std::min(size(), i0 + 256);
    const double l1 = cell_.l1(), l2 = cell_.l2(), off = cell_.offset();
    const VelocityGradient L = lgrad_;
    const LawConstants c{law_.kn, law_.kt, law_.friction, numerics_.dt, law_.normal_damping};
    const bool damped = law_.normal_damping > 0.0;
    const bool lammps = law_.lammps_conventions;
    // Raw pointers and local accumulators: the stress sums must live in registers, which they
    // cannot if the compiler has to assume the per-pair stores might alias them.
    const Kinematics* __restrict kin = kin_.data();
    const std::int32_t* __restrict row = row_start_.data();
    const PairTopo* __restrict topo = pair_j_.data();
    double* __restrict hist = pair_ft_.data();
    std::uint8_t* __restrict slide_flag = pair_slide_.data();
    PartnerForce* __restrict partner = partner_.data();
    double* __restrict fxo = fx_.data();
    double* __restrict fyo = fy_.data();
    double* __restrict tqo = tq_.data();
    BlockSums sums{};

    auto loop = [&]<bool Damped, bool Lammps>() {
        double s11 = 0.0, s12 = 0.0, s21 = 0.0, s22 = 0.0, k11 = 0.0, k22 = 0.0, k21 = 0.0,
               kiso = 0.0;
        for (std::size_t i = i0; i < i1; ++i) {
            const Kinematics ki = kin[i];
            double fxi = 0.0, fyi = 0.0, ti = 0.0;
            const std::int32_t p1 = row[i + 1];
            for (std::int32_t p = row[i]; p < p1; ++p) {
                const PairTopo pt = topo[p];
                const Kinematics& kj = kin[pt.j];
                const double dsx = kj.sx - ki.sx + pt.shx;
                const double dsy = kj.sy - ki.sy + pt.shy;
                const double dx = l1 * dsx + off * dsy;
                const double dy = l2 * dsy;
                const double rsum = ki.r + kj.r;
                const double d2 = dx * dx + dy * dy;
                // A pair that does not touch gets zero force, and its history ends.
                const double on = d2 < rsum * rsum ? 1.0 : 0.0;
                const double dist = std::sqrt(d2);
                const double inv = 1.0 / dist;
                const double nx = dx * inv, ny = dy * inv;
                const double overlap = rsum - dist;
                // Lever arms to the contact point: li + lj = dist makes rigid rotation slip-free.
                const double li = ki.r - 0.5 * overlap, lj = kj.r - 0.5 * overlap;
                const double dvx = kj.vx - ki.vx + L.l11 * dx + L.l12 * dy;
                const double dvy = kj.vy - ki.vy + L.l22 * dy;
                const double vn = dvx * nx + dvy * ny;
                const double vt = dvy * nx - dvx * ny - (li * ki.w + lj * kj.w);
                double fn, ft;
                bool slide;
                contact_force<Damped, Lammps>(c, on, overlap, vn, vt, ki.inv_m + kj.inv_m, hist[p],
                                              fn, ft, slide);
                hist[p] = ft;
                slide_flag[p] = slide;
                // Force on i: normal push away from j, tangential along t = (-ny, nx).
                const double fx = -fn * nx - ft * ny;
                const double fy = -fn * ny + ft * nx;
                fxi += fx;
                fyi += fy;
                ti += li * ft;
                partner[p] = {-fx, -fy, lj * ft};
                s11 += dx * fx;
                s12 += dx * fy;
                s21 += dy * fx;
                s22 += dy * fy;
                // Affine stiffness of the cell axes (servo gain scale).
                const double ny2 = ny * ny, nx2 = nx * nx;
                k11 += on * (dx * dx * (c.kn * nx2 + c.kt * ny2));
                k22 += on * (dy * dy * (c.kn * ny2 + c.kt * nx2));
                k21 += on * (dy * dy * (c.kn * nx2 + c.kt * ny2));
                kiso += on * (c.kn * d2);
            }
            fxo[i] = fxi;
            fyo[i] = fyi;
            tqo[i] = ti;
        }
        sums = {s11, s12, s21, s22, k11, k22, k21, kiso, 0.0};
    };
    if (damped) {
        lammps ? loop.template operator()<true, true>() : loop.template operator()<true, false>();
    } else {
        lammps ? loop.template operator()<false, true>() : loop.template operator()<false, false>();
    }
    block_sums_[block] = sums;
}

}  // namespace demlab::dem
