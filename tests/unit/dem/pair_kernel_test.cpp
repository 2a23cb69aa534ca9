// The vectorised pair kernel: every instruction set gives the bits of the generic one, and the
// generic one gives the contact law written out pair by pair (a slow, obvious oracle).
#include "dem/pair_kernel.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace k = demlab::dem::kernel;

namespace {

struct Batch {
    explicit Batch(std::size_t n)
        : in(9, std::vector<double>(n)), ft(n), out(10, std::vector<double>(n)) {}
    std::vector<std::vector<double>> in;  // dx dy ri rj dvx dvy wi wj ims
    std::vector<double> ft;
    std::vector<std::vector<double>> out;  // fx fy ti tj on slide k11 k22 k21 kiso
    k::PairBatch view() {
        return {ft.size(),     in[0].data(),  in[1].data(),  in[2].data(),  in[3].data(),
                in[4].data(),  in[5].data(),  in[6].data(),  in[7].data(),  in[8].data(),
                ft.data(),     out[0].data(), out[1].data(), out[2].data(), out[3].data(),
                out[4].data(), out[5].data(), out[6].data(), out[7].data(), out[8].data(),
                out[9].data()};
    }
};

// Listed pairs of every kind: apart, grazing, touching, deep; histories far below, near and
// above the Coulomb cap; odd counts so that vector remainders run too.
Batch random_batch(std::size_t n, unsigned seed) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    Batch b(n);
    for (std::size_t q = 0; q < n; ++q) {
        const double ri = 0.2 + 0.5 * u(rng), rj = 0.2 + 0.5 * u(rng);
        const double gap = (u(rng) - 0.6) * 0.05;  // ~60 % touching
        const double dist = ri + rj + gap, a = 6.283185307179586 * u(rng);
        b.in[0][q] = dist * std::cos(a);
        b.in[1][q] = dist * std::sin(a);
        b.in[2][q] = ri;
        b.in[3][q] = rj;
        b.in[4][q] = u(rng) - 0.5;
        b.in[5][q] = u(rng) - 0.5;
        b.in[6][q] = 2.0 * u(rng) - 1.0;
        b.in[7][q] = 2.0 * u(rng) - 1.0;
        b.in[8][q] = 1.0 / (ri * ri) + 1.0 / (rj * rj);
        b.ft[q] = (u(rng) - 0.5) * 30.0;
    }
    return b;
}

bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

}  // namespace

TEST(PairKernel, EveryInstructionSetGivesTheGenericBits) {
    const auto all = k::available_kernels();
    ASSERT_FALSE(all.empty());
    EXPECT_STREQ(all.back().isa, "generic");
    const k::Gradient L{-1e-4, 2e-3, 3e-4};
    for (int v = 0; v < k::kLawVariants; ++v) {
        for (int eq = 0; eq < 2; ++eq) {
            for (int fr = 0; fr < 2; ++fr) {
                const k::LawConstants c{800.0, 600.0, fr ? 0.0 : 0.5, 1e-3, 0.4};
                Batch ref = random_batch(1003, 11 + v);
                all.back().fn[v][eq][fr](c, L, ref.view());
                for (const k::IsaKernels& isa : all) {
                    Batch got = random_batch(1003, 11 + v);
                    isa.fn[v][eq][fr](c, L, got.view());
                    for (std::size_t q = 0; q < got.ft.size(); ++q) {
                        ASSERT_TRUE(same_bits(got.ft[q], ref.ft[q])) << isa.isa << " ft " << q;
                        const int outputs = eq ? 6 : 10;  // stiffness terms only for kt != kn
                        for (int o = 0; o < outputs; ++o)
                            ASSERT_TRUE(same_bits(got.out[o][q], ref.out[o][q]))
                                << isa.isa << " law " << v << " frictionless " << fr << " output "
                                << o << " pair " << q;
                    }
                }
            }
        }
    }
}

// The packings' compaction runs at mu = 0 on a kernel that leaves the tangential spring out. It
// must give the forces of the frictional kernel at mu = 0, bit for bit (so that a packing does
// not depend on which kernel made it), on every law variant and instruction set. The frictional
// kernel clamps each trial force to a zero of either sign; the frictionless one writes +0.
TEST(PairKernel, TheFrictionlessKernelGivesTheForcesOfTheFrictionalOneAtZeroFriction) {
    const k::Gradient L{-1e-4, 2e-3, 3e-4};
    const k::LawConstants c{800.0, 600.0, 0.0, 1e-3, 0.4};
    for (const k::IsaKernels& isa : k::available_kernels()) {
        for (int v = 0; v < k::kLawVariants; ++v) {
            for (int eq = 0; eq < 2; ++eq) {
                Batch frictional = random_batch(1003, 31 + v);
                Batch frictionless = random_batch(1003, 31 + v);
                isa.fn[v][eq][0](c, L, frictional.view());
                isa.fn[v][eq][1](c, L, frictionless.view());
                int touching = 0;
                for (std::size_t q = 0; q < frictional.ft.size(); ++q) {
                    const std::string at = std::string(isa.isa) + " law " + std::to_string(v) +
                                           " eq " + std::to_string(eq) + " pair " +
                                           std::to_string(q);
                    const double on = frictional.out[4][q];
                    ASSERT_TRUE(same_bits(frictionless.out[4][q], on)) << at;
                    EXPECT_EQ(frictional.ft[q], 0.0) << at;
                    ASSERT_TRUE(same_bits(frictionless.ft[q], 0.0)) << at;
                    for (int o : {2, 3}) {  // torques
                        EXPECT_EQ(frictional.out[o][q], 0.0) << at;
                        ASSERT_TRUE(same_bits(frictionless.out[o][q], 0.0)) << at;
                    }
                    EXPECT_EQ(frictionless.out[5][q], on) << at << ": slide";
                    if (!eq) {
                        for (int o = 6; o < 10; ++o)
                            ASSERT_TRUE(same_bits(frictionless.out[o][q], frictional.out[o][q]))
                                << at << " stiffness " << o;
                    }
                    if (on == 0.0) {  // not touching: skipped by the accumulation
                        EXPECT_EQ(frictionless.out[0][q], 0.0) << at;
                        EXPECT_EQ(frictionless.out[1][q], 0.0) << at;
                        continue;
                    }
                    ++touching;
                    for (int o : {0, 1}) {
                        // A dashpot pulling harder than the spring leaves fn = 0 (default
                        // conventions): a zero force, of either sign.
                        if (frictional.out[o][q] == 0.0)
                            EXPECT_EQ(frictionless.out[o][q], 0.0) << at;
                        else
                            ASSERT_TRUE(same_bits(frictionless.out[o][q], frictional.out[o][q]))
                                << at << " output " << o;
                    }
                }
                EXPECT_GT(touching, 400);
            }
        }
    }
}

// The integration kernel's displacement peaks (the neighbour list's rebuild test): the largest
// and second largest squared displacement since the rebuild, of different particles, on every
// instruction set, with a tie (two particles at the top) and odd counts for the remainders.
TEST(PairKernel, IntegrationReturnsTheTwoLargestDisplacementsOfDifferentParticles) {
    for (const std::size_t n : {std::size_t{1}, std::size_t{7}, std::size_t{259}}) {
        for (const bool tie : {false, true}) {
            std::mt19937_64 rng(n + tie);
            std::uniform_real_distribution<double> u(-0.02, 0.02);
            std::vector<double> kin(k::kKinStride * n), fx(n), fy(n), tq(n), theta(n), s0x(n),
                s0y(n), disp2(n);
            for (std::size_t i = 0; i < n; ++i) {
                double* p = &kin[k::kKinStride * i];
                p[0] = 0.5 + u(rng);  // sx, sy
                p[1] = 0.5 + u(rng);
                p[5] = 0.5;  // r, 1/m, 1/I (velocities and forces zero: nothing moves)
                p[6] = 1.0;
                p[7] = 8.0;
                s0x[i] = 0.5 + u(rng);
                s0y[i] = 0.5 + u(rng);
            }
            if (tie && n > 1) {  // particles 0 and n - 1: one position, one displacement, the top
                kin[k::kKinStride * (n - 1)] = kin[0];
                kin[k::kKinStride * (n - 1) + 1] = kin[1];
                s0x[0] = s0x[n - 1] = kin[0] - 0.05;
                s0y[0] = s0y[n - 1] = kin[1];
            }
            const k::StepConstants c{1e-3, 0.0, 10.0, 10.0, 0.0};
            std::vector<double> d2(n);
            for (std::size_t i = 0; i < n; ++i) {
                const double dx = 10.0 * (kin[k::kKinStride * i] - s0x[i]);
                const double dy = 10.0 * (kin[k::kKinStride * i + 1] - s0y[i]);
                d2[i] = dx * dx + dy * dy;
            }
            std::vector<double> sorted = d2;
            std::sort(sorted.begin(), sorted.end(), std::greater<>());
            const double largest = sorted[0], second = n > 1 ? sorted[1] : 0.0;
            if (tie && n > 1) {
                ASSERT_EQ(largest, second);
            }
            for (const k::IsaKernels& isa : k::available_kernels()) {
                std::vector<double> kin_copy = kin;
                const k::ParticleBatch b{
                    n,       kin_copy.data(), fx.data(),    fy.data(),  tq.data(),  nullptr,
                    nullptr, nullptr,         theta.data(), s0x.data(), s0y.data(), disp2.data()};
                const k::DisplacementPeaks peaks = isa.integrate[0][0](c, b);
                EXPECT_EQ(peaks.largest, largest) << isa.isa << " n " << n;
                EXPECT_EQ(peaks.second, second) << isa.isa << " n " << n << " tie " << tie;
            }
        }
    }
}

// The law pair by pair, as docs/physics.md states it (default conventions, no dashpot).
TEST(PairKernel, GenericKernelIsTheLinearSpringCoulombLaw) {
    const k::LawConstants c{800.0, 800.0, 0.5, 1e-3, 0.0};
    const k::Gradient L{0.0, 2e-3, 0.0};
    Batch b = random_batch(517, 5);
    const std::vector<double> ft_old = b.ft;
    k::available_kernels().back().fn[0][1][0](c, L, b.view());
    int touching = 0, sliding = 0;
    for (std::size_t q = 0; q < b.ft.size(); ++q) {
        const double dx = b.in[0][q], dy = b.in[1][q], ri = b.in[2][q], rj = b.in[3][q];
        const double dist = std::hypot(dx, dy), overlap = ri + rj - dist;
        const double nx = dx / dist, ny = dy / dist;
        if (overlap <= 0.0) {
            EXPECT_EQ(b.out[0][q], 0.0);
            EXPECT_EQ(b.ft[q], 0.0) << "history must end when a contact opens";
            EXPECT_EQ(b.out[4][q], 0.0);
            continue;
        }
        ++touching;
        const double fn = c.kn * overlap;
        const double li = ri - 0.5 * overlap, lj = rj - 0.5 * overlap;
        const double dvx = b.in[4][q] + L.l12 * dy, dvy = b.in[5][q];
        const double vt = dvy * nx - dvx * ny - (li * b.in[6][q] + lj * b.in[7][q]);
        const double trial = ft_old[q] + c.kt * vt * c.dt;
        const double ft = std::clamp(trial, -c.mu * fn, c.mu * fn);
        sliding += std::abs(trial) > c.mu * fn;
        const double tol = 1e-12 * (1.0 + std::abs(fn) + std::abs(trial));
        EXPECT_NEAR(b.ft[q], ft, tol);
        EXPECT_LE(std::abs(b.ft[q]), c.mu * fn + tol) << "Coulomb cap";  // oracle: hypot, not sqrt
        EXPECT_NEAR(b.out[0][q], -fn * nx - ft * ny, tol);
        EXPECT_NEAR(b.out[1][q], -fn * ny + ft * nx, tol);
        EXPECT_NEAR(b.out[2][q], li * ft, tol);
        EXPECT_NEAR(b.out[3][q], lj * ft, tol);
        EXPECT_EQ(b.out[4][q], 1.0);
        EXPECT_EQ(b.out[5][q], std::abs(trial) > c.mu * fn ? 1.0 : 0.0);
    }
    EXPECT_GT(touching, 200);  // the batch exercises both branches of the law
    EXPECT_GT(sliding, 20);
    EXPECT_LT(sliding, touching);
}

TEST(PairKernel, UnknownInstructionSetIsRefusedByName) {
    EXPECT_STREQ(k::kernels_named("generic").isa, "generic");
    try {
        k::kernels_named("sse9");
        FAIL() << "an unknown instruction set was accepted";
    } catch (const std::invalid_argument& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("DEMLAB_ISA='sse9'"), std::string::npos) << what;
        EXPECT_NE(what.find("generic"), std::string::npos) << what;
    }
}
