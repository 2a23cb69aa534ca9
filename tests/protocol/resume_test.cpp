// A run interrupted (cancel after a checkpoint) and resumed gives the same payload datasets as an
// uninterrupted run.
#include <unistd.h>

#include <gtest/gtest.h>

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
