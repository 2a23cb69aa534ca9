// Every series of proto/examples runs end to end, and its payload holds what the format promises.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "spec/job_estimate.hpp"
#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {
void expect_payload_basics(const std::filesystem::path& path, const std::string& series) {
    auto r = store::PayloadReader::open(path);
    EXPECT_TRUE(r.complete());
    const auto attrs = r.root_attributes();
    EXPECT_EQ(attrs["series"], series);
    EXPECT_EQ(attrs["format_version"], 1);
    for (const auto& d : r.list()) {
        EXPECT_FALSE(d.units.empty()) << d.path;
        EXPECT_FALSE(d.description.empty()) << d.path;
    }
    const auto s21 = r.read("/timeseries/sigma21");
    ASSERT_GT(s21.data.size(), 3u);
    for (double v : s21.data) EXPECT_TRUE(std::isfinite(v));
    const auto s22 = r.read("/timeseries/sigma22");
    for (std::size_t k = 1; k < s22.data.size(); ++k)
        EXPECT_NEAR(s22.data[k], -1.0, 0.02) << "row " << k;
}
// The phases of the run's wall time: none negative, together the whole, and a controller only
// where the series has one.
void expect_time_breakdown(const nlohmann::json& summary, bool constrained) {
    const auto& t = summary["time_breakdown_s"];
    double total = 0.0;
    for (const auto& [phase, seconds] : t.items()) {
        EXPECT_GE(seconds.get<double>(), -1e-6) << phase;
        total += seconds.get<double>();
    }
    EXPECT_NEAR(total, summary["wall_time_s"].get<double>(), 1e-6);
    EXPECT_GT(t["forces_and_integration"].get<double>(), 0.0);
    if (constrained)
        EXPECT_GT(t["body_force_controller"].get<double>(), 0.0);
    else
        EXPECT_EQ(t["body_force_controller"].get<double>(), 0.0);
}

// The payload the daemon's admission control estimates from the spec (spec::estimate_job) bounds
// the one the run writes from above, closely: its datasets' bytes to 0.9-1.25 (a Series IV
// increment shorter than 1/profile_interval steps writes fewer rows than the estimate counts).
void expect_estimate_matches(const nlohmann::json& canonical, const std::filesystem::path& path) {
    const auto estimate = spec::estimate_job(canonical);
    auto r = store::PayloadReader::open(path);
    double bytes = 0.0;
    for (const auto& d : r.list()) {
        double n = 1.0;
        for (auto x : d.dims) n *= static_cast<double>(x);
        const double size = d.dtype == "int32" ? 4 : d.dtype == "uint8" ? 1 : 8;
        bytes += n * size;
    }
    const double ratio = static_cast<double>(estimate.payload_bytes) / bytes;
    EXPECT_GT(ratio, 0.9) << "estimated " << estimate.payload_bytes << ", written " << bytes;
    EXPECT_LT(ratio, 1.25) << "estimated " << estimate.payload_bytes << ", written " << bytes;
}
}  // namespace

TEST(SeriesRuns, SeriesIShearsFreelyAtConstantSigma22) {
    test::QuietControl c;
    const auto p = test::scratch("series_I");
    const auto r = test::run_spec(test::canonical(test::example("series_I")), p, c);
    expect_payload_basics(p, "I");
    expect_estimate_matches(test::canonical(test::example("series_I")), p);
    EXPECT_GT(r.summary["peak_sigma21"].get<double>(), 0.1);
    EXPECT_GT(c.reports, 0);
    EXPECT_FALSE(std::filesystem::exists(p.string() + ".partial"));
    expect_time_breakdown(r.summary, false);
}

TEST(SeriesRuns, SeriesIIHoldsAUniformProfileWithZeroNetBodyForce) {
    test::QuietControl c;
    const auto p = test::scratch("series_II");
    const auto r = test::run_spec(test::canonical(test::example("series_II")), p, c);
    expect_payload_basics(p, "II");
    expect_estimate_matches(test::canonical(test::example("series_II")), p);
    // 400 disks: slice means of ~25 particles carry particle-scale noise; the end state is judged.
    EXPECT_LT(r.summary["final_tracking_error"].get<double>(), 0.10);
    auto rd = store::PayloadReader::open(p);
    for (double v : rd.read("/timeseries/body_force_net").data) EXPECT_NEAR(v, 0.0, 1e-9);
    expect_time_breakdown(r.summary, true);
}

TEST(SeriesRuns, SeriesIIIFollowsTheSinusoidAndBalancesSlabs) {
    test::QuietControl c;
    const auto p = test::scratch("series_III");
    // n = 2 on 400 disks: a wavelength of ~13 D50 carried by ~25 particles per slice (the n = 8
    // example's 0.002 D50 amplitude is below the particle-scale noise of so small a packing).
    auto spec = test::example("series_III_n8");
    spec["loading"]["n"] = 2;
    spec["loading"]["gamma_max"] = 0.01;
    spec["outputs"]["slices"] = 16;
    const auto r = test::run_spec(test::canonical(spec), p, c);
    expect_payload_basics(p, "III");
    expect_estimate_matches(test::canonical(spec), p);
    // Slab balance with the measured body forces: an identity of the force bookkeeping.
    EXPECT_LT(r.summary["max_slab_residual"].get<double>(), 1e-12);
    // Mean displacement of each slice follows the target within 10% of the amplitude here (the
    // 10,020-disk figure is in the closing note / bench).
    EXPECT_LT(r.summary["final_tracking_error"].get<double>(), 0.10);
    // The body force profile is what drives the sinusoid: it must not vanish.
    auto rd = store::PayloadReader::open(p);
    const auto bf = rd.read("/profiles/body_force");
    double worst = 0.0;
    for (double v : bf.data) worst = std::max(worst, std::abs(v));
    EXPECT_GT(worst, 0.01);
    // The imposed strain is recorded as the slice mean the strip stress is read against: the
    // imposed displacement's difference across the slice over its height (U1 = B cos(k x2 - phi)
    // here, A = 0), with gamma' and gamma'' the slice means of its derivatives likewise. A slice
    // centre value is 1 / sinc(pi n / slices) = 1.0065 times that at a gamma extreme.
    const auto B = rd.read("/profiles/B").data;
    const auto x2 = rd.read("/profiles/x2");
    const auto g = rd.read("/profiles/gamma_imposed"), gp = rd.read("/profiles/gamma_p_imposed");
    const std::size_t slices = x2.dims[1];
    const double n = 2.0, phi = spec["loading"]["phi"].get<double>();
    double largest = 0.0;
    for (std::size_t row = 0; row < B.size(); ++row) {
        const double h = 2.0 * x2.data[row * slices];  // the first slice's centre is h / 2
        const double l2 = h * static_cast<double>(slices), k = 2.0 * M_PI * n / l2;
        for (std::size_t j = 0; j < slices; ++j) {
            const double lo = j * h, hi = lo + h;
            const double mean_g = B[row] * (std::cos(k * hi - phi) - std::cos(k * lo - phi)) / h;
            const double mean_gp =
                -B[row] * k * (std::sin(k * hi - phi) - std::sin(k * lo - phi)) / h;
            EXPECT_NEAR(g.data[row * slices + j], mean_g, 1e-12) << "row " << row << " slice " << j;
            EXPECT_NEAR(gp.data[row * slices + j], mean_gp, 1e-12)
                << "row " << row << " slice " << j;
            largest = std::max(largest, std::abs(mean_g));
        }
    }
    EXPECT_GT(largest, 1e-3);  // the comparison saw a real profile
}

TEST(SeriesRuns, SeriesIVRunsAnIncrementAfterTheUniformStage) {
    test::QuietControl c;
    const auto p = test::scratch("series_IV");
    const auto r =
        test::run_spec(test::canonical(test::example("series_IV_condition1_unloading")), p, c);
    expect_payload_basics(p, "IV");
    expect_estimate_matches(test::canonical(test::example("series_IV_condition1_unloading")), p);
    EXPECT_TRUE(r.summary.contains("dsigma21"));
    EXPECT_LT(r.summary["dsigma21"].get<double>(), 0.0);  // unloading lowers the stress
}
