// The body-force controller's node sums of one particle block (HatBatch, pair_kernel.hpp),
// included by each pair_kernel_<isa>.cpp inside its anonymous namespace (no include guard on
// purpose; same rules as pair_kernel_impl.hpp).
//
// Scattering each particle onto its two nodes is a chain of dependent loads and stores that no
// instruction set shortens: ~25 cycles a particle, half of the controller's 8 % of a 10,020-disk
// Series III run. A block is a horizontal strip that reaches only a few nodes, so the kernel
// instead sums, node by node, every particle's share of that node in 8 fixed lanes (particle q in
// lane q mod 8, lanes added in a fixed tree), which vectorises and gives the same bits on every
// instruction set. Blocks that straddle the periodic seam, or reach many nodes (small
// assemblies, one block for all), keep the scatter in particle order. Which path a block takes
// depends on its data only.

constexpr std::size_t kHatLanes = 8;
constexpr int kDenseNodeLimit = 16;  // nodes a block may reach for the per-node sums

inline int min_int(int a, int b) { return b < a ? b : a; }
inline int max_int(int a, int b) { return a < b ? b : a; }

template <bool Touching, bool Force>
void scatter_onto_nodes(const HatBatch& b) {
    const int m = b.nodes;
    for (std::size_t q = 0; q < b.n; ++q) {
        const int j0 = b.node[q], j1 = j0 + 1 == m ? 0 : j0 + 1;
        const double w = b.weight[q], mi = b.mass[q];
        const double m0 = (1.0 - w) * mi, m1 = w * mi;
        NodeSums& lo = b.sums[j0];
        NodeSums& hi = b.sums[j1];
        lo.m += m0;
        hi.m += m1;
        lo.mu += m0 * b.u[q];
        hi.mu += m1 * b.u[q];
        const double t = Touching ? b.touching[q] : 1.0;
        lo.m_touching += t * m0;
        hi.m_touching += t * m1;
        lo.mv += t * m0 * b.v[q];
        hi.mv += t * m1 * b.v[q];
        if constexpr (Force) {
            const double f = t * b.fx[q];
            lo.mf += (1.0 - w) * f;
            hi.mf += w * f;
        }
    }
}

// Eight lanes as GCC vector types: each operation is the lane-wise IEEE one on every instruction
// set (four SSE2, two AVX2 or one AVX-512 instruction), so the bits cannot depend on it, and the
// vectorisation does not hang on the optimiser's cost model.
typedef double LaneD __attribute__((vector_size(kHatLanes * sizeof(double))));
typedef long long LaneL __attribute__((vector_size(kHatLanes * sizeof(long long))));
typedef std::int32_t LaneI __attribute__((vector_size(kHatLanes * sizeof(std::int32_t))));

// By reference: vector types passed by value would change the ABI between instruction sets.
template <class V, class T>
void load_lanes(V& x, const T* p) {
    __builtin_memcpy(&x, p, sizeof x);
}

inline double lane_sum(const LaneD& a) {
    return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

// Node k's sums over the particles [begin, end) of the block, which hold every particle that
// reaches node k (the others would add exact zeros): particle q's share is 1 - w where j0 = k,
// w where j0 = k - 1.
template <bool Touching, bool Force>
void sum_onto_node(const HatBatch& b, int k, std::size_t begin, std::size_t end, NodeSums& out) {
    const std::size_t n = b.n, full = n - n % kHatLanes;
    LaneD am{}, amu{}, amt{}, amv{}, amf{};
    // Whole groups of lanes from the one holding `begin` (the same lanes as a pass over all).
    const std::size_t groups_end = end < full ? end : full;
    for (std::size_t q0 = begin - begin % kHatLanes; q0 < groups_end; q0 += kHatLanes) {
        LaneI j0;
        LaneD w, mass, u, v, touching;
        load_lanes(j0, b.node + q0);
        load_lanes(w, b.weight + q0);
        load_lanes(mass, b.mass + q0);
        load_lanes(u, b.u + q0);
        load_lanes(v, b.v + q0);
        const LaneL j = __builtin_convertvector(j0, LaneL);
        const LaneD none{};
        const LaneD share = j == k ? 1.0 - w : (j == k - 1 ? w : none);
        const LaneD mk = share * mass;
        am += mk;
        amu += mk * u;
        LaneD mt = mk;
        if constexpr (Touching) {
            load_lanes(touching, b.touching + q0);
            mt = touching * mk;
        }
        amt += mt;
        amv += mt * v;
        if constexpr (Force) {
            LaneD f;
            load_lanes(f, b.fx + q0);
            LaneD ft = share * f;
            if constexpr (Touching) ft = touching * ft;
            amf += ft;
        }
    }
    // The block's partial group (the last block of the packing), lane by lane.
    for (std::size_t q = full; q < end; ++q) {
        const std::size_t l = q - full;
        const double w = b.weight[q];
        const double share = b.node[q] == k ? 1.0 - w : (b.node[q] == k - 1 ? w : 0.0);
        const double mk = share * b.mass[q];
        am[l] += mk;
        amu[l] += mk * b.u[q];
        const double mt = Touching ? b.touching[q] * mk : mk;
        amt[l] += mt;
        amv[l] += mt * b.v[q];
        if constexpr (Force) amf[l] += (Touching ? b.touching[q] * share : share) * b.fx[q];
    }
    out.m += lane_sum(am);
    out.mu += lane_sum(amu);
    out.m_touching += lane_sum(amt);
    out.mv += lane_sum(amv);
    if constexpr (Force) out.mf += lane_sum(amf);
}

template <bool Touching, bool Force>
NodeRange hat_sum_kernel(const HatBatch& b) {
    const std::size_t n = b.n;
    const int m = b.nodes;
    const double md = m;
    const double* __restrict kin = b.kin;
    const std::int32_t* __restrict imx = b.imx;
    const std::int32_t* __restrict imy = b.imy;
    const double* __restrict refx = b.refx;
    const double* __restrict refy = b.refy;
    double* __restrict u = b.u;
    double* __restrict v = b.v;
    std::int32_t* __restrict node = b.node;
    double* __restrict weight = b.weight;
    const double l1 = b.l1, off = b.offset, f11 = b.f11, f12 = b.f12;
    int lo = m, hi = -1;  // over j0
#pragma GCC ivdep
    for (std::size_t q = 0; q < n; ++q) {
        // Simulation::horizontal_fluctuations' expressions, to the bit.
        const double* k = kin + kKinStride * q;
        const double sy = k[1];
        const int ty = static_cast<int>(sy);
        const double height = sy - (sy < static_cast<double>(ty) ? ty - 1 : ty);  // in [0, 1)
        u[q] = (l1 * (k[0] + imx[q]) + off * (sy + imy[q])) - (f11 * refx[q] + f12 * refy[q]);
        v[q] = k[2];
        const double x = height * md - 0.5;  // node j sits at x = j
        const int t = static_cast<int>(x);
        const int below = x < static_cast<double>(t) ? t - 1 : t;  // floor(x), in [-1, m - 1]
        weight[q] = x - below;
        const int j0 = below < 0 ? m - 1 : below;
        node[q] = j0;
        lo = min_int(lo, j0);
        hi = max_int(hi, j0);
    }
    if (hi < lo) return {m, -1};
    // A particle on node m - 1 shares with node 0: the block straddles the seam.
    if (hi == m - 1 || hi + 2 - lo > kDenseNodeLimit) {
        scatter_onto_nodes<Touching, Force>(b);
        return hi == m - 1 ? NodeRange{0, m - 1} : NodeRange{lo, hi + 1};
    }
    // The particles were sorted by cell rows at the last rebuild, so those of one node lie in a
    // stretch of about half the block: each node's pass runs over the stretch of its two values
    // of j0 only.
    std::size_t first[kDenseNodeLimit], last[kDenseNodeLimit];
    for (int j = 0; j < kDenseNodeLimit; ++j) first[j] = n, last[j] = 0;
    for (std::size_t q = 0; q < n; ++q) last[node[q] - lo] = q + 1;
    for (std::size_t q = n; q-- > 0;) first[node[q] - lo] = q;
    for (int k = lo; k <= hi + 1; ++k) {
        const int below = k - 1 - lo, at = k - lo;  // j0 = k - 1 and j0 = k (in range or not)
        std::size_t begin = n, end = 0;
        for (const int j : {below, at})
            if (j >= 0 && j <= hi - lo) {
                begin = first[j] < begin ? first[j] : begin;
                end = last[j] > end ? last[j] : end;
            }
        if (begin < end) sum_onto_node<Touching, Force>(b, k, begin, end, b.sums[k]);
    }
    return {lo, hi + 1};
}

constexpr HatSumFn kHatSumTable[2][2] = {
    {&hat_sum_kernel<false, false>, &hat_sum_kernel<false, true>},
    {&hat_sum_kernel<true, false>, &hat_sum_kernel<true, true>},
};
