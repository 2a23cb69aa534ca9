// A run interrupted (cancel after a checkpoint) and resumed gives the same payload datasets as an
// uninterrupted run.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include "dem/simulation.hpp"
#include "store/payload_reader.hpp"
#include "support/run_support.hpp"

using namespace demlab;

TEST(Resume, CancelledAndResumedRunEqualsUninterruptedRun) {
    auto spec = test::example("series_III_n8");
    spec["loading"]["n"] = 2;
    spec["numerics"]["checkpoint_interval"] = 1000;
    const auto canonical = test::canonical(spec);
    test::QuietControl straight;
    const auto a = test::scratch("resume_a");
    test::run_spec(canonical, a, straight);

    const auto b = test::scratch("resume_b");
    test::QuietControl interrupted;
    interrupted.cancel_after = straight.reports / 2;
    EXPECT_THROW(test::run_spec(canonical, b, interrupted), run::Cancelled);
    EXPECT_TRUE(std::filesystem::exists(b.string() + ".ckpt"));
    test::QuietControl again;
    const auto r = test::run_spec(canonical, b, again);
    EXPECT_TRUE(r.summary["resumed"].get<bool>());

    auto ra = store::PayloadReader::open(a), rb = store::PayloadReader::open(b);
    std::size_t compared = 0;
    for (const auto& d : ra.list()) {
        ASSERT_TRUE(rb.has_dataset(d.path)) << d.path;
        if (d.path.rfind("/timeseries/", 0) != 0 && d.path.rfind("/profiles/", 0) != 0) continue;
        EXPECT_EQ(ra.read(d.path).data, rb.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_GT(compared, 20u);
}

// Stored and cached packings outlive a change of the DEM state's layout: the committed packings
// were saved in layout 2 (before the contact flags of the body forces) and must restore as they
// are, not be made again (minutes at 10,020 disks) or reported unknown (a stored assembly).
TEST(Resume, PackingsSavedInTheOlderStateLayoutStillRestore) {
    int old_layout = 0;
    for (const auto& e : std::filesystem::directory_iterator(
             std::filesystem::path(DEMLAB_TEST_DATA) / "assemblies")) {
        if (e.path().extension() != ".h5") continue;
        const auto blob = store::PayloadReader::open(e.path()).read_blob("/assembly/dem_state");
        std::uint32_t version = 0;
        ASSERT_GE(blob.size(), 12u);
        std::memcpy(&version, blob.data() + 8, sizeof version);  // after the 8-byte magic
        if (version == 2) ++old_layout;
        const auto sim = dem::Simulation::restore_state(blob, 1);
        EXPECT_GT(sim.size(), 0u) << e.path();
        EXPECT_TRUE(sim.touching().empty()) << e.path();  // no body forces in a packing
    }
    EXPECT_GT(old_layout, 0);  // the older layout's path is exercised
}

// A cancel (or a drain, or a wall-time limit: the same poll) while the packing is being made ends
// the run as cancelled, not as a failed compaction: run::Cancelled is a runtime_error, and the
// generator's catch-all had filed it as demlab.numerics.004 "cancelled".
TEST(Resume, ACancelDuringAssemblyGenerationIsACancel) {
    nlohmann::json spec = test::example("series_I");
    spec["assembly"]["generate"]["particles"] = 64;  // a packing no test has made: generated here
    spec["seed"] = 9001;
    test::QuietControl control;
    control.cancel = true;
    try {
        test::run_spec(test::canonical(spec), test::scratch("cancel_in_assembly"), control);
        FAIL() << "the run was not cancelled";
    } catch (const run::Cancelled&) {
        SUCCEED();
    } catch (const run::RunError& e) {
        FAIL() << "filed as " << e.code() << ": " << e.what();
    }
}
