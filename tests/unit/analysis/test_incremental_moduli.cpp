// Table 2 moduli from Series IV increments of a synthetic material with known moduli.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "analysis/incremental_moduli.hpp"
#include "analysis/moduli_fit.hpp"

namespace demlab::analysis {
namespace {

// dσ21 = G± dγ + B1 |dγ'| + B2± dγ'' with the paper's values at one γo.
struct Material {
    double G_plus = 40.0, G_minus = 150.0, B1 = -14.0, B2_plus = -100.0, B2_minus = -16.0;
    double respond(double dg, double dgp, double dgpp) const {
        return (dg >= 0 ? G_plus : G_minus) * dg + B1 * dgp +
               (dgpp >= 0 ? B2_plus : B2_minus) * dgpp;
    }
};

std::vector<IncrementSample> campaign(const Material& m, double gamma_o, int seeds, double noise_sd,
                                      std::mt19937_64& rng) {
    std::normal_distribution<double> noise(0.0, noise_sd);
    const double s = 1e-3;
    std::vector<IncrementSample> out;
    for (int k = 0; k < seeds; ++k) {
        const IncrementSample shapes[] = {
            {gamma_o, 1, s, 0, 0, 0},       {gamma_o, 1, -s, 0, 0, 0},
            {gamma_o, 2, 0, s, 0, 0},       {gamma_o, 3, 0, 0, s, 0},
            {gamma_o, 3, 0, 0, -s, 0},      {gamma_o, 4, s, 0.4 * s, 0, 0},
            {gamma_o, 5, -s, 0.4 * s, 0, 0}};
        for (IncrementSample x : shapes) {
            x.dsigma21 = m.respond(x.dgamma, x.dgamma_p, x.dgamma_pp) + noise(rng) * s;
            out.push_back(x);
        }
    }
    return out;
}

TEST(IncrementalModuli, ExactIncrementsGiveTheModuliExactly) {
    std::mt19937_64 rng(1);
    const Material m;
    auto samples = campaign(m, 0.01, 1, 0.0, rng);
    const auto more = campaign(Material{90.0, 160.0, -3.0, -50.0, -20.0}, 0.005, 1, 0.0, rng);
    samples.insert(samples.end(), more.begin(), more.end());
    const auto rows = incremental_moduli(samples);
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[0].gamma_o, 0.005);  // sorted by gamma_o
    const Table2Row& r = rows[1];
    EXPECT_NEAR(r.G_plus.mean, 40.0, 1e-9);
    EXPECT_NEAR(r.G_minus.mean, 150.0, 1e-9);
    EXPECT_NEAR(r.B1_zero.mean, -14.0, 1e-9);
    EXPECT_NEAR(r.B1_plus.mean, -14.0, 1e-9);  // uncoupled material: the same B1 at every ratio
    EXPECT_NEAR(r.B1_minus.mean, -14.0, 1e-9);
    EXPECT_NEAR(r.B2_plus.mean, -100.0, 1e-9);
    EXPECT_NEAR(r.B2_minus.mean, -16.0, 1e-9);
    EXPECT_EQ(r.G_plus.n, 1);
    EXPECT_EQ(r.G_plus.standard_error, 0.0);
    EXPECT_NEAR(rows[0].B1_zero.mean, -3.0, 1e-9);
}

// Conditions 4 and 5 strain their reading levels by less than condition 1 does (their increments
// are sized to one peak strain), and G^ep falls with the amplitude, so subtracting condition 1's
// G^ep dγ misreads B1; the uniform control (the same dγ alone) removes the G^ep part exactly.
TEST(IncrementalModuli, UniformControlsRemoveTheAmplitudeDependentLoadingPart) {
    auto respond = [](double dg, double dgp) {  // G^ep = 100 (1 − |dγ|/0.002), B1 = −14
        const double G = (dg >= 0 ? 100.0 : 300.0) * (1.0 - std::abs(dg) / 0.002);
        return G * dg - 14.0 * dgp;
    };
    const double s = 1e-3, s45 = 0.5 * s;  // conditions 4 and 5 at half condition 1's dγ
    std::vector<IncrementSample> samples;
    for (long long seed : {1, 2, 3}) {
        for (auto [condition, dg, dgp, control] : {std::tuple{1, s, 0.0, false},
                                                   {1, -s, 0.0, false},
                                                   {4, s45, 0.4 * s45, false},
                                                   {5, -s45, 0.4 * s45, false},
                                                   {4, s45, 0.4 * s45, true},
                                                   {5, -s45, 0.4 * s45, true}}) {
            IncrementSample x{0.01, condition, dg, dgp, 0.0, 0.0};
            x.seed = seed, x.uniform_control = control;
            x.dsigma21 = control ? respond(dg, 0.0) : respond(dg, dgp);
            samples.push_back(x);
        }
    }
    const auto rows = incremental_moduli(samples);
    ASSERT_EQ(rows.size(), 1u);
    const Table2Row& r = rows[0];
    EXPECT_EQ(r.G_plus.n, 3);  // controls are not samples of condition 1 or 4
    EXPECT_EQ(r.B1_plus.n, 3);
    EXPECT_NEAR(r.B1_plus_control.mean, -14.0, 1e-9);
    EXPECT_NEAR(r.B1_minus_control.mean, -14.0, 1e-9);
    EXPECT_EQ(r.B1_plus_control.n, 3);
    // Condition 1's G^ep (50 at dγ = 1e-3) against the 75 that dγ = 5e-4 sees: B1 off by
    // (75 − 50) / 0.4 = 62.5 loading and (225 − 150) / 0.4 = 187.5 unloading.
    EXPECT_NEAR(r.B1_plus.mean, -14.0 + 62.5, 1e-6);
    EXPECT_NEAR(r.B1_minus.mean, -14.0 - 187.5, 1e-6);
}

// A rate-dependent state relaxes by its seed's and condition's amount where an increment's
// reading levels stop straining (dγ = 0: conditions 2 and 3), and not where they go on straining,
// loading or unloading (1±, 4, 5). Every condition has its hold here (a campaign may run them
// all); subtracting them where the strain stops, and only there, gives the moduli back exactly.
// Subtracting the holds of 1, 4 and 5 too would put G^ep,± off by the relaxation over dγ
// (9–17 p0 here) and B1 at ±0.4 with them.
TEST(IncrementalModuli, HoldsRemoveTheRelaxationWhereTheReadingLevelsStopStrainingOnly) {
    std::mt19937_64 rng(3);
    const Material m;
    const double relax[2][5] = {{-0.017, -0.012, -0.020, -0.015, -0.011},
                                {-0.009, -0.014, -0.016, -0.010, -0.013}};
    std::vector<IncrementSample> samples;
    for (int seed = 0; seed < 2; ++seed)
        for (IncrementSample x : campaign(m, 0.01, 1, 0.0, rng)) {
            x.seed = seed + 1;
            if (needs_hold(x)) x.dsigma21 += relax[seed][x.condition - 1];
            samples.push_back(x);
        }
    const auto biased = incremental_moduli(samples);
    ASSERT_EQ(biased.size(), 1u);
    EXPECT_GT(std::abs(biased[0].B2_plus.mean - m.B2_plus), 10.0);  // 0.013 p0 over 1e-3
    EXPECT_NEAR(biased[0].G_plus.mean, m.G_plus, 1e-9);  // a straining level needs no hold
    EXPECT_NEAR(biased[0].G_minus.mean, m.G_minus, 1e-9);
    EXPECT_EQ(biased[0].without_hold, 6);
    EXPECT_EQ(biased[0].read_as_measured, 8);
    for (int seed = 0; seed < 2; ++seed)
        for (int condition = 1; condition <= 5; ++condition) {
            IncrementSample h{0.01, condition, 0, 0, 0, relax[seed][condition - 1]};
            h.hold = true;
            h.seed = seed + 1;
            samples.push_back(h);
        }
    const auto rows = incremental_moduli(samples);
    ASSERT_EQ(rows.size(), 1u);
    const Table2Row& r = rows[0];
    EXPECT_EQ(r.holds_subtracted, 6);
    EXPECT_EQ(r.without_hold, 0);
    EXPECT_EQ(r.read_as_measured, 8);
    EXPECT_EQ(r.G_plus.n, 2);  // holds are controls, not samples
    for (const auto& [e, truth] : {std::pair{r.G_plus, m.G_plus},
                                   {r.G_minus, m.G_minus},
                                   {r.B1_zero, m.B1},
                                   {r.B1_plus, m.B1},
                                   {r.B1_minus, m.B1},
                                   {r.B2_plus, m.B2_plus},
                                   {r.B2_minus, m.B2_minus}})
        EXPECT_NEAR(e.mean, truth, 1e-9);
    // A hold corrects its own seed only: with seed 2's holds gone, its increments stay biased.
    std::erase_if(samples, [](const IncrementSample& x) { return x.hold && x.seed == 2; });
    const auto half = incremental_moduli(samples);
    EXPECT_EQ(half[0].holds_subtracted, 3);
    EXPECT_EQ(half[0].without_hold, 3);
    EXPECT_GT(std::abs(half[0].B2_plus.mean - m.B2_plus), 1.0);
}

// A hold belongs to the increments that leave their reading levels' strain unchanged.
TEST(IncrementalModuli, OnlyIncrementsWithoutStrainAtTheReadingLevelsNeedAHold) {
    EXPECT_FALSE(needs_hold({0.01, 1, 1e-3, 0, 0, 0}));
    EXPECT_FALSE(needs_hold({0.01, 1, -1e-3, 0, 0, 0}));
    EXPECT_FALSE(needs_hold({0.01, 4, 1e-3, 4e-4, 0, 0}));
    EXPECT_FALSE(needs_hold({0.01, 5, -1e-3, 4e-4, 0, 0}));
    EXPECT_TRUE(needs_hold({0.01, 2, 0, 1e-3, 0, 0}));
    EXPECT_TRUE(needs_hold({0.01, 3, 0, 0, 1e-3, 0}));
    EXPECT_TRUE(needs_hold({-0.01, 3, 0, 0, -1e-3, 0}));
}

// Loading and unloading are judged against the stage's direction, and B1 is taken in it: a
// mirrored campaign (γo < 0, every increment and dσ21 negated), holds included, gives the same
// table.
TEST(IncrementalModuli, AMirroredCampaignGivesTheSameTable) {
    const Material m;
    std::mt19937_64 rng(4);
    std::vector<IncrementSample> plus, minus;
    for (IncrementSample x : campaign(m, 0.01, 1, 0.0, rng)) {
        if (needs_hold(x)) x.dsigma21 -= 0.015;
        plus.push_back(x);
        IncrementSample y = x;
        y.gamma_o = -x.gamma_o, y.dgamma = -x.dgamma, y.dgamma_pp = -x.dgamma_pp;
        y.dsigma21 = -x.dsigma21;
        minus.push_back(y);
    }
    for (int condition = 2; condition <= 3; ++condition) {
        IncrementSample h{0.01, condition, 0, 0, 0, -0.015};
        h.hold = true;
        plus.push_back(h);
        h.gamma_o = -0.01, h.dsigma21 = 0.015;
        minus.push_back(h);
    }
    const auto a = incremental_moduli(plus), b = incremental_moduli(minus);
    ASSERT_EQ(a.size(), 1u);
    ASSERT_EQ(b.size(), 1u);
    EXPECT_EQ(b[0].holds_subtracted, 3);
    for (const auto& [x, y, truth] : {std::tuple{a[0].G_plus, b[0].G_plus, m.G_plus},
                                      {a[0].G_minus, b[0].G_minus, m.G_minus},
                                      {a[0].B1_zero, b[0].B1_zero, m.B1},
                                      {a[0].B1_plus, b[0].B1_plus, m.B1},
                                      {a[0].B1_minus, b[0].B1_minus, m.B1},
                                      {a[0].B2_plus, b[0].B2_plus, m.B2_plus},
                                      {a[0].B2_minus, b[0].B2_minus, m.B2_minus}}) {
        EXPECT_NEAR(x.mean, truth, 1e-9);
        EXPECT_NEAR(y.mean, truth, 1e-9);
    }
}

TEST(IncrementalModuli, NoisySamplesGiveTheModuliWithinTheirStandardErrors) {
    std::mt19937_64 rng(2);
    const Material m;
    const auto rows = incremental_moduli(campaign(m, 0.02, 24, 5.0, rng));
    ASSERT_EQ(rows.size(), 1u);
    const Table2Row& r = rows[0];
    const std::pair<Estimate, double> checks[] = {
        {r.G_plus, m.G_plus}, {r.G_minus, m.G_minus}, {r.B1_zero, m.B1},       {r.B1_plus, m.B1},
        {r.B1_minus, m.B1},   {r.B2_plus, m.B2_plus}, {r.B2_minus, m.B2_minus}};
    for (const auto& [e, truth] : checks) {
        EXPECT_EQ(e.n, 24);
        EXPECT_GT(e.standard_error, 0.0);
        EXPECT_NEAR(e.mean, truth, 4.0 * e.standard_error);
    }
    // B1 at ±0.4 carries G's uncertainty (dγ/|dγ'| = 2.5 times it) on top of its own scatter.
    EXPECT_GT(r.B1_plus.standard_error, 2.5 * r.G_plus.standard_error);
}

TEST(IncrementalModuli, BadSamplesAreRefusedWithTheFieldNamed) {
    auto message = [](std::vector<IncrementSample> s) {
        try {
            incremental_moduli(s);
        } catch (const FitError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message({{0.01, 6, 1e-3, 0, 0, 0.1}}).find("samples[0].condition"),
              std::string::npos);
    EXPECT_NE(message({{0.01, 1, 0.0, 0, 0, 0.1}}).find("samples[0].dgamma"), std::string::npos);
    EXPECT_NE(message({{0.01, 1, 1e-3, 0, 0, 0.1}, {0.01, 3, 0, 0, 0.0, 0.1}})
                  .find("samples[1].dgamma_pp"),
              std::string::npos);
    EXPECT_NE(message({{0.01, 2, 0, 1e-3, 0, std::nan("")}}).find("dsigma21"), std::string::npos);
    EXPECT_TRUE(incremental_moduli({}).empty());
    // A partial campaign: B1 at +0.4 cannot be separated without G^ep,+, the rest is measured.
    const std::vector<IncrementSample> some{{0.01, 4, 1e-3, 4e-4, 0, 0.1},
                                            {0.01, 2, 0, 1e-3, 0, -0.014}};
    const auto partial = incremental_moduli(some);
    ASSERT_EQ(partial.size(), 1u);
    EXPECT_EQ(partial[0].B1_plus.n, 0);
    EXPECT_TRUE(std::isnan(partial[0].B1_plus.mean));
    EXPECT_NEAR(partial[0].B1_zero.mean, -14.0, 1e-9);
}

}  // namespace
}  // namespace demlab::analysis
