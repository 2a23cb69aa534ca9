// Series II holds the shear uniform, so sigma21(x2) must be uniform within its statistical error:
// over independent packings the mean strip stress of every slice agrees with the cell mean. One
// packing is not enough: the constraint holds the weaker zones that would localise, and the stress
// it takes to do so is a realisation's own pattern (mode 1 of a 400-disk cell carries ~0.1 p0).
// The same statistic must see the sinusoid of a Series III run, or the check would be vacuous.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <iterator>

#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {
// Seed 3's 400-disk packing needs five times the compaction steps of these: CI time, not physics.
constexpr int kSeedList[] = {1, 2, 4};
constexpr int kSeeds = static_cast<int>(std::size(kSeedList));

// Time-averaged strip stress of each slice over the second half of the driving measure.
std::vector<double> late_profile(const std::filesystem::path& payload) {
    auto r = store::PayloadReader::open(payload);
    const auto lambda = r.read("/profiles/lambda").data;
    const auto s21 = r.read("/profiles/sigma21_strip");
    const std::size_t rows = s21.dims[0], slices = s21.dims[1];
    const double end = lambda.back();
    std::vector<double> mean(slices, 0.0);
    int used = 0;
    for (std::size_t k = 0; k < rows; ++k) {
        if (lambda[k] < 0.5 * end) continue;
        for (std::size_t j = 0; j < slices; ++j) mean[j] += s21.data[k * slices + j];
        ++used;
    }
    EXPECT_GE(used, 4);
    for (double& v : mean) v /= used;
    return mean;
}

// Largest |slice mean - cell mean| over the seeds, in units of the standard error of a slice mean
// (scatter across seeds pooled over the slices).
double largest_deviation_in_standard_errors(const std::string& name, nlohmann::json spec) {
    std::vector<std::vector<double>> profiles;
    for (const int seed : kSeedList) {
        spec["seed"] = seed;
        test::QuietControl control;
        const auto payload = test::scratch(name + "_seed" + std::to_string(seed));
        test::run_spec(test::canonical(spec), payload, control);
        profiles.push_back(late_profile(payload));
    }
    const std::size_t slices = profiles[0].size();
    std::vector<double> mean(slices, 0.0);
    double grand = 0.0;
    for (const auto& p : profiles)
        for (std::size_t j = 0; j < slices; ++j) {
            mean[j] += p[j] / kSeeds;
            grand += p[j] / (kSeeds * static_cast<double>(slices));
        }
    double pooled =
        0.0;  // variance across seeds, pooled over slices (each seed's own level removed)
    for (const auto& p : profiles) {
        double level = 0.0;
        for (double v : p) level += v / static_cast<double>(slices);
        for (std::size_t j = 0; j < slices; ++j)
            pooled += std::pow(p[j] - level - (mean[j] - grand), 2);
    }
    pooled /= static_cast<double>(slices) * (kSeeds - 1);
    const double standard_error = std::sqrt(pooled / kSeeds);
    double worst = 0.0;
    for (std::size_t j = 0; j < slices; ++j)
        worst = std::max(worst, std::abs(mean[j] - grand) / standard_error);
    return worst;
}
}  // namespace

TEST(StressUniformity, SeriesIIStressIsUniformAlongX2WithinItsStatisticalError) {
    const double z = largest_deviation_in_standard_errors("uniform_II", test::example("series_II"));
    std::printf("largest |slice mean - cell mean| = %.2f standard errors\n", z);
    EXPECT_LT(z, 4.0);  // 32 slices: |z| > 4 anywhere has a chance of ~0.2% for a uniform field
}

TEST(StressUniformity, TheSameStatisticSeesTheSinusoidOfSeriesIII) {
    auto spec = test::example("series_III_n8");
    spec["material"] = test::example("series_II")["material"];  // the same packings as above
    spec["loading"]["n"] = 2;
    spec["loading"]["gamma_max"] = 0.01;
    const double z = largest_deviation_in_standard_errors("uniform_III", spec);
    std::printf("largest |slice mean - cell mean| = %.2f standard errors\n", z);
    EXPECT_GT(z, 6.0);
}
