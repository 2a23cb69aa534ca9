#pragma once
// What "ran stably" means for a hard case, judged on the payload's time series rather than on
// what the runner prints: every row finite, kinetic energy per particle far below the elastic
// scale, sigma22 held by the servo once it has settled, overlaps small next to a diameter.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

namespace demlab::test {

struct Timeseries {
    std::vector<double> gamma, sigma21, sigma22, kinetic_energy, mean_overlap, max_overlap,
        tracking_error, unbalanced;
};

inline Timeseries read_timeseries(const std::filesystem::path& payload) {
    auto r = store::PayloadReader::open(payload);
    auto col = [&](const char* name) { return r.read(std::string("/timeseries/") + name).data; };
    return {col("gamma"),          col("sigma21"),         col("sigma22"),
            col("kinetic_energy"), col("mean_overlap"),    col("max_overlap"),
            col("tracking_error"), col("unbalanced_force")};
}

struct StabilityLimits {
    double sigma22 = -1.0;           ///< the servo's target (p0)
    double sigma22_rel_tol = 0.02;   ///< |sigma22 / target - 1| once settled, every row
    double sigma22_mean_tol = 0.01;  ///< |mean sigma22 / target - 1| once settled
    double settle_fraction = 0.2;    ///< leading share of the rows not judged for the servo
    double ke_per_particle = 1e-3;   ///< p0 D50^2; quasi-static shear is orders below
    double max_overlap = 0.02;       ///< D50
    std::size_t particles = 400;
    std::string tag;  ///< prefix of the recorded figures (several runs in one test)
};

/// Worst values seen, for the report of a failing case.
struct StabilityFigures {
    double worst_sigma22_rel = 0.0, mean_sigma22_rel = 0.0, max_ke_per_particle = 0.0,
           max_overlap = 0.0;
};

/// The figures of a time series, judged by nothing; `finite` is false (and the rest incomplete)
/// at the first row with a non-finite value.
struct SeriesFigures : StabilityFigures {
    bool finite = true;
    std::size_t rows = 0;
};

inline SeriesFigures stability_figures(const Timeseries& t, const StabilityLimits& lim) {
    SeriesFigures f;
    const std::size_t rows = t.sigma22.size();
    f.rows = rows;
    const auto first = static_cast<std::size_t>(lim.settle_fraction * static_cast<double>(rows));
    double mean22 = 0.0;
    for (std::size_t k = 0; k < rows; ++k) {
        f.finite = std::isfinite(t.sigma21[k]) && std::isfinite(t.sigma22[k]) &&
                   std::isfinite(t.kinetic_energy[k]) && std::isfinite(t.max_overlap[k]) &&
                   std::isfinite(t.gamma[k]);
        if (!f.finite) return f;
        f.max_ke_per_particle = std::max(f.max_ke_per_particle,
                                         t.kinetic_energy[k] / static_cast<double>(lim.particles));
        f.max_overlap = std::max(f.max_overlap, t.max_overlap[k]);
        if (k >= first) {
            f.worst_sigma22_rel =
                std::max(f.worst_sigma22_rel, std::abs(t.sigma22[k] / lim.sigma22 - 1.0));
            mean22 += t.sigma22[k] / static_cast<double>(rows - first);
        }
    }
    f.mean_sigma22_rel = std::abs(mean22 / lim.sigma22 - 1.0);
    return f;
}

inline StabilityFigures expect_stable(const Timeseries& t, const StabilityLimits& lim) {
    const SeriesFigures f = stability_figures(t, lim);
    EXPECT_GT(f.rows, 5u) << "too few rows to judge";
    EXPECT_TRUE(f.finite) << "a row is not finite";
    if (!f.finite) return f;
    EXPECT_LT(f.mean_sigma22_rel, lim.sigma22_mean_tol);
    // The figures go into the test report (ctest --output-junit, --gtest_output=xml).
    ::testing::Test::RecordProperty(lim.tag + "mean_sigma22_rel",
                                    std::to_string(f.mean_sigma22_rel));
    ::testing::Test::RecordProperty(lim.tag + "worst_sigma22_rel",
                                    std::to_string(f.worst_sigma22_rel));
    ::testing::Test::RecordProperty(lim.tag + "max_ke_per_particle",
                                    std::to_string(f.max_ke_per_particle));
    ::testing::Test::RecordProperty(lim.tag + "max_overlap", std::to_string(f.max_overlap));
    EXPECT_LT(f.max_ke_per_particle, lim.ke_per_particle);
    EXPECT_LT(f.max_overlap, lim.max_overlap);
    EXPECT_LT(f.worst_sigma22_rel, lim.sigma22_rel_tol);
    return f;
}

/// Runs a raw (not yet canonical) spec; the payload is left in the cache's runs/ folder.
struct CaseRun {
    run::Result result;
    Timeseries series;
};

/// Where run_case(name, ...) leaves its payload (this process's file).
inline std::filesystem::path scratch_path(const std::string& name) {
    return std::filesystem::path(DEMLAB_TEST_CACHE) / "runs" /
           ("stability_" + name + "-" + std::to_string(::getpid()) + ".h5");
}

inline CaseRun run_case(const std::string& name, const nlohmann::json& raw) {
    QuietControl c;
    const auto p = scratch("stability_" + name);
    CaseRun out{run_spec(canonical(raw), p, c), {}};
    out.series = read_timeseries(p);
    return out;
}

/// A small Series I/II spec on the 400-disk seed-1 packing of the examples.
inline nlohmann::json base_spec(const std::string& series) {
    nlohmann::json s = example("series_I");
    s["series"] = series;
    s.erase("label");
    return s;
}

}  // namespace demlab::test
