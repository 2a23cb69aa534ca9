// The contact force loop: the hot path. One block of rows of the half neighbour list.
#include <algorithm>
#include <cmath>
#include <vector>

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

void Simulation::pair_pass(std::size_t block, bool scatter) {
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

    // Geometry first, for the whole block: branch vectors, then their lengths and inverses in a
    // plain loop over arrays. The square root and the division are the long-latency steps of a
    // pair; done per pair inside the force loop they serialise it, done here they pipeline
    // (and vectorise). IEEE sqrt and division are exactly rounded, so the values are the same.
    const std::int32_t pbeg = row[i0], pend = row[i1];
    const auto npb = static_cast<std::size_t>(pend - pbeg);
    thread_local std::vector<double> scratch;
    if (scratch.size() < 5 * npb) scratch.resize(5 * npb);
    double* __restrict gx = scratch.data();
    double* __restrict gy = gx + npb;
    double* __restrict gd2 = gy + npb;
    double* __restrict gdist = gd2 + npb;
    double* __restrict ginv = gdist + npb;
    for (std::size_t i = i0; i < i1; ++i) {
        const double sxi = kin[i].sx, syi = kin[i].sy;
        for (std::int32_t p = row[i]; p < row[i + 1]; ++p) {
            const PairTopo pt = topo[p];
            const double dsx = kin[pt.j].sx - sxi + pt.shx;
            const double dsy = kin[pt.j].sy - syi + pt.shy;
            const auto q = static_cast<std::size_t>(p - pbeg);
            gx[q] = l1 * dsx + off * dsy;
            gy[q] = l2 * dsy;
        }
    }
    for (std::size_t q = 0; q < npb; ++q) gd2[q] = gx[q] * gx[q] + gy[q] * gy[q];
    for (std::size_t q = 0; q < npb; ++q) gdist[q] = std::sqrt(gd2[q]);
    for (std::size_t q = 0; q < npb; ++q) ginv[q] = 1.0 / gdist[q];

    auto loop = [&]<bool Damped, bool Lammps, bool EqualStiffness, bool Scatter>() {
        double s11 = 0.0, s12 = 0.0, s21 = 0.0, s22 = 0.0, k11 = 0.0, k22 = 0.0, k21 = 0.0,
               kiso = 0.0;
        for (std::size_t i = i0; i < i1; ++i) {
            const Kinematics ki = kin[i];
            double fxi = 0.0, fyi = 0.0, ti = 0.0;
            const std::int32_t p1 = row[i + 1];
            for (std::int32_t p = row[i]; p < p1; ++p) {
                const PairTopo pt = topo[p];
                const Kinematics& kj = kin[pt.j];
                const auto q = static_cast<std::size_t>(p - pbeg);
                const double dx = gx[q], dy = gy[q], d2 = gd2[q];
                const double rsum = ki.r + kj.r;
                // A pair that does not touch gets zero force, and its history ends.
                const double on = d2 < rsum * rsum ? 1.0 : 0.0;
                const double dist = gdist[q];
                const double inv = ginv[q];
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
                partner[p] = {-fx, -fy, lj * ft};  // kept for the contact diagnostics
                if constexpr (Scatter) {
                    fxo[pt.j] += -fx;
                    fyo[pt.j] += -fy;
                    tqo[pt.j] += lj * ft;
                }
                s11 += dx * fx;
                s12 += dx * fy;
                s21 += dy * fx;
                s22 += dy * fy;
                // Affine stiffness of the cell axes (the servo's gain scale). With kt = kn (the
                // paper's law) normal and tangential shares add up to kn |x_a|^2 per axis, so
                // only the squared branch components of the contacts are summed.
                if constexpr (EqualStiffness) {
                    k11 += on * (dx * dx);
                    k22 += on * (dy * dy);
                } else {
                    const double ny2 = ny * ny, nx2 = nx * nx;
                    k11 += on * (dx * dx * (c.kn * nx2 + c.kt * ny2));
                    k22 += on * (dy * dy * (c.kn * ny2 + c.kt * nx2));
                    k21 += on * (dy * dy * (c.kn * nx2 + c.kt * ny2));
                    kiso += on * (c.kn * d2);
                }
            }
            if constexpr (Scatter) {
                fxo[i] += fxi;
                fyo[i] += fyi;
                tqo[i] += ti;
            } else {
                fxo[i] = fxi;
                fyo[i] = fyi;
                tqo[i] = ti;
            }
        }
        if constexpr (EqualStiffness) {
            k11 *= c.kn;
            k22 *= c.kn;
            k21 = k22;
            kiso = k11 + k22;
        }
        sums = {s11, s12, s21, s22, k11, k22, k21, kiso, 0.0};
    };
    // One kernel per law variant, so that none carries the branches of another.
    const bool equal = law_.kt == law_.kn;
    auto pick = [&]<bool Damped, bool Lammps>() {
        if (scatter) {
            equal ? loop.template operator()<Damped, Lammps, true, true>()
                  : loop.template operator()<Damped, Lammps, false, true>();
        } else {
            equal ? loop.template operator()<Damped, Lammps, true, false>()
                  : loop.template operator()<Damped, Lammps, false, false>();
        }
    };
    if (damped) {
        lammps ? pick.template operator()<true, true>() : pick.template operator()<true, false>();
    } else {
        lammps ? pick.template operator()<false, true>() : pick.template operator()<false, false>();
    }
    block_sums_[block] = sums;
}

}  // namespace demlab::dem
