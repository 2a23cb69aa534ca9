// The contact force loop: the hot path. One block of rows of the half neighbour list, in chunks
// of rows whose pairs fit in L1: gather each pair into arrays, run the vectorised kernel
// (pair_kernel.hpp), then add its results onto the particles in the fixed row order.
#include <algorithm>
#include <vector>

#include "dem/pair_kernel.hpp"
#include "dem/simulation.hpp"

namespace demlab::dem {

namespace {
// Pairs per chunk: the chunk's arrays (about 20 doubles per pair) stay in L1 between the three
// phases. Chunks end at row boundaries, so the sums below run in the order of one plain loop
// over the rows whatever the chunking.
constexpr std::int32_t kChunkPairs = 192;

// The arrays of one chunk (per thread, reused): the kernel's inputs and outputs.
struct ChunkArrays {
    std::vector<double> storage;
    double *dx, *dy, *ri, *rj, *dvx, *dvy, *wi, *wj, *ims;
    double *fx, *fy, *ti, *tj, *on, *slide, *k11, *k22, *k21, *kiso;

    void reserve(std::size_t n) {
        constexpr std::size_t kArrays = 19;
        if (storage.size() < kArrays * n) storage.resize(kArrays * n);
        double* next = storage.data();
        for (double** a : {&dx, &dy, &ri, &rj, &dvx, &dvy, &wi, &wj, &ims, &fx, &fy, &ti, &tj, &on,
                           &slide, &k11, &k22, &k21, &kiso}) {
            *a = next;
            next += n;
        }
    }
    kernel::PairBatch batch(std::size_t n, double* ft) const {
        return {n,  dx, dy, ri, rj, dvx,   dvy, wi,  wj,  ims, ft,
                fx, fy, ti, tj, on, slide, k11, k22, k21, kiso};
    }
};
}  // namespace

void Simulation::pair_pass(std::size_t block, bool scatter, bool record) {
    const std::size_t i0 = block_begin(block);
    const std::size_t i1 = block_begin(block + 1);
    const double l1 = cell_.l1(), l2 = cell_.l2(), off = cell_.offset();
    const kernel::LawConstants c{law_.kn, law_.kt, law_.friction, numerics_.dt,
                                 law_.normal_damping};
    const kernel::Gradient L{lgrad_.l11, lgrad_.l12, lgrad_.l22};
    const bool damped = law_.normal_damping > 0.0;
    const bool equal = law_.kt == law_.kn;
    const bool frictionless = law_.friction == 0.0;  // a packing's compaction
    const kernel::KernelFn contact_kernel = kernel::selected_kernels().fn[static_cast<int>(
        kernel::law_variant(damped, law_.lammps_conventions))][equal ? 1 : 0][frictionless ? 1 : 0];
    // Reactions go straight onto j, except (several threads) onto a particle that rows of
    // another thread also load: those go to the pair's slot (pair_target_) for particle_pass's
    // gather. Every pair's partner_ entry and slide flag, which only the contact diagnostics
    // read, are kept for the last step of a run() call.
    const bool keep_pairs = record;
    const std::int32_t* __restrict target = pair_target_.data();
    const Kinematics* __restrict kin = kin_.data();
    const std::int32_t* __restrict row = row_start_.data();
    const PairTopo* __restrict topo = pair_j_.data();
    double* __restrict hist = pair_ft_.data();
    std::uint8_t* __restrict slide_flag = pair_slide_.data();
    PartnerForce* __restrict partner = partner_.data();
    double* __restrict fxo = fx_.data();
    double* __restrict fyo = fy_.data();
    double* __restrict tqo = tq_.data();
    thread_local ChunkArrays chunk;

    double s11 = 0.0, s12 = 0.0, s21 = 0.0, s22 = 0.0, k11 = 0.0, k22 = 0.0, k21 = 0.0, kiso = 0.0;
    for (std::size_t ia = i0; ia < i1;) {
        std::size_t ib = ia + 1;  // a row longer than a chunk is a chunk of its own
        while (ib < i1 && row[ib + 1] - row[ia] <= kChunkPairs) ++ib;
        const std::int32_t pbeg = row[ia];
        const auto np = static_cast<std::size_t>(row[ib] - pbeg);
        chunk.reserve(np);
        double* __restrict gx = chunk.dx;
        double* __restrict gy = chunk.dy;
        double* __restrict gri = chunk.ri;
        double* __restrict grj = chunk.rj;
        double* __restrict gdvx = chunk.dvx;
        double* __restrict gdvy = chunk.dvy;
        double* __restrict gwi = chunk.wi;
        double* __restrict gwj = chunk.wj;
        double* __restrict gims = chunk.ims;

        // Gather: branch vectors across the periodic images, radii, velocity differences, spins.
        const std::int32_t* __restrict owner = pair_owner_.data() + pbeg;
        const PairTopo* __restrict ctopo = topo + pbeg;
        for (std::size_t q = 0; q < np; ++q) {
            const Kinematics& ki = kin[owner[q]];
            const PairTopo pt = ctopo[q];
            const Kinematics& kj = kin[pt.j];
            const double dsx = kj.sx - ki.sx + pt.shx;
            const double dsy = kj.sy - ki.sy + pt.shy;
            gx[q] = l1 * dsx + off * dsy;
            gy[q] = l2 * dsy;
            gri[q] = ki.r;
            grj[q] = kj.r;
            gdvx[q] = kj.vx - ki.vx;
            gdvy[q] = kj.vy - ki.vy;
            if (!frictionless) {
                gwi[q] = ki.w;
                gwj[q] = kj.w;
            }
            if (damped) gims[q] = ki.inv_m + kj.inv_m;
        }

        // Pairs of consecutive rows are contiguous: the history is updated in place.
        const kernel::PairBatch b = chunk.batch(np, hist + pbeg);
        contact_kernel(c, L, b);

        // Add onto the particles in row order; the stress and servo-stiffness sums likewise.
        const double* __restrict rfx = b.fx;
        const double* __restrict rfy = b.fy;
        const double* __restrict rti = b.ti;
        const double* __restrict rtj = b.tj;
        const double* __restrict ron = b.on;
        auto accumulate = [&]<bool Scatter, bool Keep, bool Equal, bool Frictionless>() {
            for (std::size_t i = ia; i < ib; ++i) {
                double fxi = 0.0, fyi = 0.0, ti = 0.0;
                for (std::int32_t p = row[i]; p < row[i + 1]; ++p) {
                    const auto q = static_cast<std::size_t>(p - pbeg);
                    // A pair that does not touch adds only zeros (+0 or -0) onto sums that start
                    // at +0: leaving it out changes no bit, and saves a third of the scatters.
                    if constexpr (!Keep) {
                        if (ron[q] == 0.0) continue;
                    }
                    const double fx = rfx[q], fy = rfy[q], dx = gx[q], dy = gy[q];
                    fxi += fx;
                    fyi += fy;
                    if constexpr (!Frictionless) ti += rti[q];  // else zeros onto zeros
                    if constexpr (Keep) {
                        partner[p] = {-fx, -fy, rtj[q]};
                        slide_flag[p] = b.slide[q] != 0.0;
                    }
                    const std::int32_t j = Scatter ? topo[p].j : target[p];
                    fxo[j] += -fx;
                    fyo[j] += -fy;
                    if constexpr (!Frictionless) tqo[j] += rtj[q];
                    s11 += dx * fx;
                    s12 += dx * fy;
                    s21 += dy * fx;
                    s22 += dy * fy;
                    // Affine stiffness of the cell axes (the servo's gain scale). With kt = kn
                    // (the paper's law) normal and tangential shares add up to kn |x_a|^2 per
                    // axis, so only the squared branch components of the contacts are summed.
                    if constexpr (Equal) {
                        k11 += ron[q] * (dx * dx);
                        k22 += ron[q] * (dy * dy);
                    } else {
                        k11 += b.k11[q];
                        k22 += b.k22[q];
                        k21 += b.k21[q];
                        kiso += b.kiso[q];
                    }
                }
                // (A gathered particle receives nothing else in place: its own-row share stays
                // apart, and the gather puts it between the reactions of earlier and later rows.)
                fxo[i] += fxi;
                fyo[i] += fyi;
                if constexpr (!Frictionless) tqo[i] += ti;
            }
        };
        // One loop per case, so that none carries the tests of another. Frictionless pairs
        // carry no torque (the diagnostics' last step keeps the general loop).
        auto with_equal = [&]<bool Scatter, bool Keep>() {
            if (equal) {
                frictionless && !Keep
                    ? accumulate.template operator()<Scatter, Keep, true, true>()
                    : accumulate.template operator()<Scatter, Keep, true, false>();
            } else {
                accumulate.template operator()<Scatter, Keep, false, false>();
            }
        };
        if (scatter) {
            keep_pairs ? with_equal.template operator()<true, true>()
                       : with_equal.template operator()<true, false>();
        } else {
            keep_pairs ? with_equal.template operator()<false, true>()
                       : with_equal.template operator()<false, false>();
        }
        ia = ib;
    }
    if (equal) {
        k11 *= c.kn;
        k22 *= c.kn;
        k21 = k22;
        kiso = k11 + k22;
    }
    block_sums_[block] = {s11, s12, s21, s22, k11, k22, k21, kiso, 0.0};
}

}  // namespace demlab::dem
