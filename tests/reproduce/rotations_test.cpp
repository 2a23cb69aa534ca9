// Series III's rotation statistics on synthetic snapshots: every particle turns with the
// mean-field rotation −γ/2 except one rattler per slice (no contacts), which spins by 3 rad.
// With rattlers excluded the ratio is 1 and the spins are the mean-field spin's; counted in,
// the one rattler of eleven moves a slice's mean by more than the mean-field rotation itself.
#include <gtest/gtest.h>

#include <cmath>

#include "reproduce/measure_parts.hpp"

namespace demlab::reproduce {
namespace {

constexpr std::size_t kSlices = 4, kPerSlice = 11;  // ten particles and a rattler

PayloadData run_with_rattlers(int rattler_contacts) {
    PayloadData r;
    r.spec = {{"loading", {{"n", 8}, {"phi", 0.0}}}};
    r.profile_lambda = {0.5, 1.0};
    const double l2 = 8.0;
    r.slices.resize(kSlices);
    for (std::size_t j = 0; j < kSlices; ++j) {
        const double g_end = 0.01 * (j % 2 ? 1.0 : -2.0) * (1.0 + 0.1 * j);
        SliceHistory& h = r.slices[j];
        h.gamma = {0.5 * g_end, g_end};
        h.gamma_p = h.gamma_pp = h.sigma21 = h.dilation = {0.0, 0.0};
    }
    Snapshot a{0.96, l2, {}, {}, {}}, b{0.99, l2, {}, {}, {}};
    for (std::size_t j = 0; j < kSlices; ++j)
        for (std::size_t k = 0; k < kPerSlice; ++k) {
            const double y = (j + (k + 0.5) / kPerSlice) * l2 / kSlices;
            const double g_end = r.slices[j].gamma.back();
            const bool rattler = k == kPerSlice - 1;
            for (Snapshot* s : {&a, &b}) {
                s->y.push_back(y);
                // Mean-field rotation −γ/2 at the snapshot, plus ±1e-4 rad of particle scatter.
                const double theta = -0.5 * g_end * s->lambda + (k % 2 ? 1e-4 : -1e-4);
                s->rotation.push_back(rattler ? 3.0 * s->lambda : theta);
                s->contacts.push_back(rattler ? rattler_contacts : 4);
            }
        }
    r.snapshots = {a, b};
    return r;
}

TEST(SeriesIIIRotations, RattlersAreLeftOutOfTheRotationAndSpinStatistics) {
    const auto excluded = measure_series_iii_local({run_with_rattlers(1)}, {0.0, 1.0});
    EXPECT_NEAR(excluded.rotation_ratio.mean, 1.0, 1e-9);
    // The scatter is ±1e-4 rad at both snapshots: increments equal the mean-field increment.
    EXPECT_LT(excluded.spin_ratio.mean, 1e-6);
    // The same run with the spinning particles in contact: each slice's mean moves by 0.3 rad.
    const auto counted = measure_series_iii_local({run_with_rattlers(2)}, {0.0, 1.0});
    EXPECT_GT(std::abs(counted.rotation_ratio.mean - 1.0), 1.0);
    EXPECT_GT(counted.spin_ratio.mean, 1.0);
    ASSERT_EQ(excluded.rotations.size(), kSlices);
    for (const auto& p : excluded.rotations) EXPECT_NEAR(p.rotation_mean, p.mean_field, 1e-9);
}

}  // namespace
}  // namespace demlab::reproduce
