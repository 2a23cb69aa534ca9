// outputs.void_cells on a 400-disk Series I run: the recorded cells tile the torus (F = E - V,
// areas sum to the cell), their area-weighted gradients sum to the cell's own increment, and a run
// resumed from a checkpoint taken inside an increment writes the same cells.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <numeric>

#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

namespace {

nlohmann::json spec_with_voids() {
    auto spec = test::example("series_I");
    spec["loading"]["gamma_max"] = 0.0005;
    spec["outputs"]["snapshots"] = {0.0, 0.0002};
    spec["outputs"]["void_cells"] = true;
    spec["outputs"]["void_cell_increment"] = 1e-4;
    return spec;
}

void expect_cells_tile_the_torus(const store::PayloadReader& r, const std::string& g) {
    const auto a = r.attributes(g);
    const auto area = r.read(g + "/area").data;
    const auto grad = r.read(g + "/gradient").data;
    const auto valence = r.read(g + "/valence").data;
    const auto offsets = r.read(g + "/vertex_offsets").data;
    const auto ids = r.read(g + "/vertex_ids").data;
    const auto faces = a["faces"].get<std::int64_t>();
    ASSERT_EQ(static_cast<std::int64_t>(area.size()), faces);
    EXPECT_EQ(a["non_disc_faces"].get<std::int64_t>(), 0);
    EXPECT_EQ(faces, a["edges"].get<std::int64_t>() - a["vertices"].get<std::int64_t>());  // Euler
    EXPECT_GT(faces, 150);
    // Mean valence 2E/F (every edge borders two faces).
    const double vsum = std::accumulate(valence.begin(), valence.end(), 0.0);
    EXPECT_DOUBLE_EQ(vsum, 2.0 * a["edges"].get<double>());
    EXPECT_EQ(offsets.back(), vsum);
    EXPECT_EQ(ids.size(), static_cast<std::size_t>(vsum));

    const double cell_area = a["l1"].get<double>() * a["l2"].get<double>();
    double total = 0.0, s[4] = {0, 0, 0, 0};
    for (std::size_t k = 0; k < area.size(); ++k) {
        EXPECT_GT(area[k], 0.0);
        total += area[k];
        for (int q = 0; q < 4; ++q) s[q] += area[k] * grad[4 * k + q];
    }
    EXPECT_NEAR(total, cell_area, 1e-10 * cell_area);
    const auto G = a["cell_gradient"].get<std::vector<double>>();
    const double dgamma = a["mean_shear_increment"].get<double>();
    EXPECT_NEAR(dgamma, 1e-4, 2e-5);  // one increment of about void_cell_increment
    EXPECT_DOUBLE_EQ(G[1], dgamma);
    for (int q = 0; q < 4; ++q)
        EXPECT_NEAR(s[q] / cell_area, G[q], 1e-9 * std::abs(dgamma)) << "component " << q;
    // The shearing is not uniform at the void scale.
    const auto ratio = r.read(g + "/shear_ratio").data;
    const double spread = *std::max_element(ratio.begin(), ratio.end()) -
                          *std::min_element(ratio.begin(), ratio.end());
    EXPECT_GT(spread, 0.5);
}

}  // namespace

TEST(VoidCellsRun, CellsTileTheTorusAndSumToTheCellGradient) {
    test::QuietControl c;
    const auto p = test::scratch("void_cells");
    test::run_spec(test::canonical(spec_with_voids()), p, c);
    auto r = store::PayloadReader::open(p);
    for (const char* g : {"/snapshots/0000/void_cells", "/snapshots/0001/void_cells"}) {
        SCOPED_TRACE(g);
        expect_cells_tile_the_torus(r, g);
    }
    for (const auto& d : r.list()) {
        EXPECT_FALSE(d.units.empty()) << d.path;
        EXPECT_FALSE(d.description.empty()) << d.path;
    }
}

TEST(VoidCellsRun, NotRecordedUnlessAsked) {
    test::QuietControl c;
    const auto p = test::scratch("void_cells_off");
    auto spec = spec_with_voids();
    spec["outputs"].erase("void_cells");
    spec["loading"]["gamma_max"] = 0.0002;
    test::run_spec(test::canonical(spec), p, c);
    auto r = store::PayloadReader::open(p);
    for (const auto& d : r.list()) EXPECT_EQ(d.path.find("void"), std::string::npos) << d.path;
}

TEST(VoidCellsRun, ResumedInsideAnIncrementWritesTheSameCells) {
    auto spec = spec_with_voids();
    spec["numerics"]["checkpoint_interval"] = 200;
    const auto canonical = test::canonical(spec);
    test::QuietControl straight;
    const auto a = test::scratch("void_cells_a");
    test::run_spec(canonical, a, straight);
    const auto b = test::scratch("void_cells_b");
    test::QuietControl interrupted;
    interrupted.cancel_after_experiment = straight.experiment_reports / 2;
    EXPECT_THROW(test::run_spec(canonical, b, interrupted), run::Cancelled);
    test::QuietControl again;
    test::run_spec(canonical, b, again);
    auto ra = store::PayloadReader::open(a), rb = store::PayloadReader::open(b);
    std::size_t compared = 0;
    for (const auto& d : ra.list()) {
        if (d.path.find("/void_cells/") == std::string::npos) continue;
        ASSERT_TRUE(rb.has_dataset(d.path)) << d.path;
        EXPECT_EQ(ra.read(d.path).data, rb.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_EQ(compared, 16u);
}
