// The body-force controller's node-sum kernel: each particle's node and weight are the hat
// interpolation's, the sums are those of scattering every particle onto its two nodes (a slow,
// obvious oracle), and every instruction set gives the generic bits, on each of the kernel's
// paths: a strip of a few nodes (per-node lanes), a block across the periodic seam and one that
// reaches many nodes (the scatter in particle order).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "dem/pair_kernel.hpp"

namespace k = demlab::dem::kernel;

namespace {

constexpr int kNodes = 100;

struct Block {
    std::vector<double> kin, refx, refy, mass, touching, fx, u, v, weight;
    std::vector<std::int32_t> imx, imy, node;
    std::vector<k::NodeSums> sums = std::vector<k::NodeSums>(kNodes);
    double l1 = 101.3, offset = 2.7, f11 = 1.0003, f12 = 0.021;

    k::HatBatch view(bool flags, bool forces) {
        return {mass.size(),
                kNodes,
                kin.data(),
                imx.data(),
                imy.data(),
                refx.data(),
                refy.data(),
                mass.data(),
                flags ? touching.data() : nullptr,
                l1,
                offset,
                f11,
                f12,
                forces ? fx.data() : nullptr,
                u.data(),
                v.data(),
                node.data(),
                weight.data(),
                sums.data()};
    }
};

// n particles with reduced heights sy drawn from [lo, hi) (shifted by one where sy < 0 or >= 1:
// within a skin of the cell, as between rebuilds), every other field random.
Block random_block(std::size_t n, double lo, double hi, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> unit(0.0, 1.0);
    Block b;
    b.kin.assign(k::kKinStride * n, 0.0);
    for (std::size_t q = 0; q < n; ++q) {
        b.kin[k::kKinStride * q + 0] = unit(rng);
        b.kin[k::kKinStride * q + 1] = lo + (hi - lo) * unit(rng);
        b.kin[k::kKinStride * q + 2] = unit(rng) - 0.5;
        b.imx.push_back(static_cast<std::int32_t>(rng() % 5) - 2);
        b.imy.push_back(static_cast<std::int32_t>(rng() % 3) - 1);
        b.refx.push_back(100.0 * unit(rng));
        b.refy.push_back(100.0 * unit(rng));
        b.mass.push_back(0.2 + unit(rng));
        b.touching.push_back(unit(rng) < 0.85 ? 1.0 : 0.0);
        b.fx.push_back(unit(rng) - 0.3);
    }
    b.u.resize(n);
    b.v.resize(n);
    b.weight.resize(n);
    b.node.resize(n);
    return b;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// The oracle: per particle, its height, hat nodes and fluctuation displacement written out.
void expect_oracle(const Block& b, bool flags, bool forces, k::NodeRange range, const char* isa) {
    std::vector<k::NodeSums> want(kNodes);
    int lo = kNodes, hi = -1;
    for (std::size_t q = 0; q < b.mass.size(); ++q) {
        const double sy = b.kin[k::kKinStride * q + 1];
        const double s = (sy - std::floor(sy)) * kNodes;
        const int below = static_cast<int>(std::floor(s - 0.5));
        const double w = s - 0.5 - below;
        const int j0 = (below + kNodes) % kNodes, j1 = (j0 + 1) % kNodes;
        ASSERT_EQ(b.node[q], j0) << isa << " particle " << q;
        ASSERT_TRUE(same_bits(b.weight[q], w)) << isa << " particle " << q;
        lo = std::min({lo, j0, j1});
        hi = std::max({hi, j0, j1});
        const double u =
            (b.l1 * (b.kin[k::kKinStride * q] + b.imx[q]) + b.offset * (sy + b.imy[q])) -
            (b.f11 * b.refx[q] + b.f12 * b.refy[q]);
        const double v = b.kin[k::kKinStride * q + 2], t = flags ? b.touching[q] : 1.0;
        for (const auto& [j, share] : {std::pair{j0, 1.0 - w}, std::pair{j1, w}}) {
            k::NodeSums& x = want[j];
            x.m += share * b.mass[q];
            x.mu += share * b.mass[q] * u;
            x.m_touching += t * share * b.mass[q];
            x.mv += t * share * b.mass[q] * v;
            x.mf += t * share * b.fx[q];
        }
    }
    EXPECT_EQ(range.lo, lo) << isa;
    EXPECT_EQ(range.hi, hi) << isa;
    for (int j = 0; j < kNodes; ++j) {
        const k::NodeSums &got = b.sums[j], &x = want[j];
        const double tol = 1e-13 * std::max(1.0, x.m * 100.0);
        EXPECT_NEAR(got.m, x.m, 1e-13 * std::max(1.0, x.m)) << isa << " node " << j;
        EXPECT_NEAR(got.mu, x.mu, tol) << isa << " node " << j;
        EXPECT_NEAR(got.m_touching, x.m_touching, 1e-13 * std::max(1.0, x.m))
            << isa << " node " << j;
        EXPECT_NEAR(got.mv, x.mv, tol) << isa << " node " << j;
        EXPECT_NEAR(got.mf, forces ? x.mf : 0.0, tol) << isa << " node " << j;
    }
}

struct Case {
    const char* what;
    std::size_t n;
    double lo, hi;
};
// 253 particles: 31 whole lane groups and a partial one.
constexpr Case kCases[] = {
    {"a strip of six nodes", 253, 0.402, 0.457},
    {"across the seam", 253, -0.02, 0.03},
    {"thirty nodes", 253, 0.2, 0.5},
    {"one node apart", 17, 0.6031, 0.6039},
};

}  // namespace

TEST(HatSums, EachPathGivesTheScatteredSumsAndEveryInstructionSetTheGenericBits) {
    const auto all = k::available_kernels();
    for (const Case& c : kCases) {
        for (const bool flags : {false, true})
            for (const bool forces : {false, true}) {
                SCOPED_TRACE(std::string(c.what) + (flags ? ", touching flags" : ", no flags") +
                             (forces ? ", forces" : ""));
                Block ref = random_block(c.n, c.lo, c.hi, 7);
                const k::NodeRange ref_range =
                    all.back().hat_sums[flags][forces](ref.view(flags, forces));
                expect_oracle(ref, flags, forces, ref_range, all.back().isa);
                for (const k::IsaKernels& isa : all) {
                    Block got = random_block(c.n, c.lo, c.hi, 7);
                    const k::NodeRange range = isa.hat_sums[flags][forces](got.view(flags, forces));
                    EXPECT_EQ(range.lo, ref_range.lo) << isa.isa;
                    EXPECT_EQ(range.hi, ref_range.hi) << isa.isa;
                    for (std::size_t q = 0; q < c.n; ++q) {
                        ASSERT_EQ(got.node[q], ref.node[q]) << isa.isa;
                        ASSERT_TRUE(same_bits(got.weight[q], ref.weight[q])) << isa.isa;
                    }
                    for (int j = 0; j < kNodes; ++j) {
                        const k::NodeSums &a = got.sums[j], &e = ref.sums[j];
                        ASSERT_TRUE(same_bits(a.m, e.m) && same_bits(a.mu, e.mu) &&
                                    same_bits(a.m_touching, e.m_touching) &&
                                    same_bits(a.mv, e.mv) && same_bits(a.mf, e.mf))
                            << isa.isa << " node " << j;
                    }
                }
            }
    }
}

// The sums are added to what the nodes hold (a block's share on top of the others').
TEST(HatSums, AddsOntoTheNodesItReaches) {
    Block once = random_block(253, 0.402, 0.457, 3);
    const k::HatSumFn sums = k::selected_kernels().hat_sums[1][1];
    sums(once.view(true, true));
    Block twice = random_block(253, 0.402, 0.457, 3);
    sums(twice.view(true, true));
    sums(twice.view(true, true));
    for (int j = 0; j < kNodes; ++j) {
        EXPECT_DOUBLE_EQ(twice.sums[j].m, 2.0 * once.sums[j].m) << j;
        EXPECT_DOUBLE_EQ(twice.sums[j].mv, 2.0 * once.sums[j].mv) << j;
        EXPECT_DOUBLE_EQ(twice.sums[j].mf, 2.0 * once.sums[j].mf) << j;
    }
}
