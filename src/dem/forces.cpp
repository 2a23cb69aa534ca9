// The contact force loop: the hot path. One block of rows of the half neighbour list.
#include <algorithm>
#include <cmath>

#include "dem/simulation.hpp"

namespace demlab::dem {

namespace {
struct LawConstants {
    double kn, kt, mu, dt, zeta;
};

// Force of one contact. Damped / LAMMPS variants are template flags so that the default law
// (undamped, elastic-only Coulomb cap) carries no dead branches in the inner loop.
template <bool Damped, bool Lammps>
inline void contact_force(const LawConstants& c, double overlap, double vn, double vt,
                          double inv_meff_sum, double ft_old, double& fn, double& ft, bool& slide) {
    double fn_spring = c.kn * overlap;
    fn = fn_spring;
    if constexpr (Damped) {
        const double meff = 1.0 / inv_meff_sum;
        fn -= 2.0 * c.zeta * std::sqrt(c.kn * meff) * vn;
    }
    double cap;
    if constexpr (Lammps) {
        cap = c.mu * std::abs(fn);
    } else {
        fn = std::max(fn, 0.0);
        cap = c.mu * fn_spring;
    }
    ft = ft_old + c.kt * vt * c.dt;
    slide = false;
    if (ft > cap) {
        ft = cap;
        slide = true;
    } else if (ft < -cap) {
        ft = -cap;
        slide = true;
    }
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
    BlockSums sums{};

    auto loop = [&]<bool Damped, bool Lammps>() {
        for (std::size_t i = i0; i < i1; ++i) {
            const Kinematics ki = kin_[i];
            double fxi = 0.0, fyi = 0.0, ti = 0.0;
            const std::int32_t p1 = row_start_[i + 1];
            for (std::int32_t p = row_start_[i]; p < p1; ++p) {
                const PairTopo pt = pair_j_[p];
                const Kinematics& kj = kin_[pt.j];
                const double dsx = kj.sx - ki.sx + pt.shx;
                const double dsy = kj.sy - ki.sy + pt.shy;
                const double dx = l1 * dsx + off * dsy;
                const double dy = l2 * dsy;
                const double rsum = ki.r + kj.r;
                const double d2 = dx * dx + dy * dy;
                if (d2 >= rsum * rsum) {
                    pair_ft_[p] = 0.0;  // contact lost: history ends
                    pair_slide_[p] = 0;
                    partner_[p] = {0.0, 0.0, 0.0};
                    continue;
                }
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
                contact_force<Damped, Lammps>(c, overlap, vn, vt, ki.inv_m + kj.inv_m, pair_ft_[p],
                                              fn, ft, slide);
                pair_ft_[p] = ft;
                pair_slide_[p] = slide;
                // Force on i: normal push away from j, tangential along t = (-ny, nx).
                const double fx = -fn * nx - ft * ny;
                const double fy = -fn * ny + ft * nx;
                fxi += fx;
                fyi += fy;
                ti += li * ft;
                partner_[p] = {-fx, -fy, lj * ft};
                sums.s11 += dx * fx;
                sums.s12 += dx * fy;
                sums.s21 += dy * fx;
                sums.s22 += dy * fy;
                // Affine stiffness of the cell axes (servo gain scale).
                const double ny2 = ny * ny, nx2 = nx * nx;
                sums.k11 += dx * dx * (c.kn * nx2 + c.kt * ny2);
                sums.k22 += dy * dy * (c.kn * ny2 + c.kt * nx2);
                sums.k21 += dy * dy * (c.kn * nx2 + c.kt * ny2);
                sums.kiso += c.kn * d2;
            }
            fx_[i] = fxi;
            fy_[i] = fyi;
            tq_[i] = ti;
        }
    };
    if (damped) {
        lammps ? loop.template operator()<true, true>() : loop.template operator()<true, false>();
    } else {
        lammps ? loop.template operator()<false, true>() : loop.template operator()<false, false>();
    }
    block_sums_[block] = sums;
}

}  // namespace demlab::dem
