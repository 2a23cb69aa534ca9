// Two worker threads writing two payloads at once (and a third reading a third file) must not
// corrupt anything: the module serialises all HDF5 calls through one lock.

#include <gtest/gtest.h>

#include <atomic>
#include <thread>

#include "store/payload_reader.hpp"
#include "store/payload_writer.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

constexpr int kRows = 3000;

void write_one(const std::filesystem::path& path, double offset) {
    auto w = PayloadWriter::create(path, testing::sample_info());
    w.create_table("/timeseries/t", 1, {"1", "time"});
    w.create_table("/profiles/u1", 3, {"D50", "displacement"});
    for (int s = 0; s < kRows; ++s) {
        const double v = offset + s;
        w.append_row("/timeseries/t", std::span<const double>(&v, 1));
        w.append_row("/profiles/u1", std::vector<double>{v, -v, 2 * v});
        if (s % 250 == 0) {
            w.flush();
            w.write_array("/snapshots/" + std::to_string(s) + "/x", std::vector<double>{v}, {1},
                          {"D50", "x"});
        }
    }
    w.finalize(1.0, kRows);
}

void check_one(const std::filesystem::path& path, double offset) {
    const auto r = PayloadReader::open(path);
    ASSERT_TRUE(r.complete());
    const auto t = r.read("/timeseries/t");
    const auto u = r.read("/profiles/u1");
    ASSERT_EQ(t.data.size(), static_cast<std::size_t>(kRows));
    ASSERT_EQ(u.data.size(), static_cast<std::size_t>(3 * kRows));
    for (int s = 0; s < kRows; ++s) {
        ASSERT_EQ(t.data[static_cast<std::size_t>(s)], offset + s);
        ASSERT_EQ(u.data[static_cast<std::size_t>(3 * s + 2)], 2 * (offset + s));
    }
    EXPECT_EQ(r.list().size(), 2u + (kRows + 249) / 250);
}

TEST(StoreConcurrency, TwoThreadsWriteTwoPayloads) {
    testing::TempDir dir;
    write_one(dir / "ref.h5", 0.5);  // read concurrently by a third thread
    std::atomic<bool> done{false};
    std::atomic<int> reads{0};
    std::thread reader([&] {
        while (!done) {
            check_one(dir / "ref.h5", 0.5);
            ++reads;
        }
    });
    std::thread a([&] { write_one(dir / "a.h5", 1000.0); });
    std::thread b([&] { write_one(dir / "b.h5", -5000.0); });
    a.join();
    b.join();
    done = true;
    reader.join();
    check_one(dir / "a.h5", 1000.0);
    check_one(dir / "b.h5", -5000.0);
    EXPECT_GT(reads.load(), 0);
}

}  // namespace
}  // namespace demlab::store
