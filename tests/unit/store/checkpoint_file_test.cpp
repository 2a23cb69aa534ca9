#include "store/checkpoint_file.hpp"

#include <gtest/gtest.h>

#include <cstring>

#include "store/atomic_file.hpp"
#include "store/error.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

CheckpointFile sample() {
    CheckpointFile ck;
    ck.version = 3;
    ck.spec_hash = "sha256:feedbeef";
    ck.row_counts = {{"/timeseries/sigma21", 1200}, {"/profiles/u1", 40}, {"/timeseries/t", 0}};
    for (int i = 0; i < 1000; ++i) ck.state.push_back(std::byte(i % 251));
    return ck;
}

void expect_corrupt(const std::vector<std::byte>& bytes, const std::string& why) {
    try {
        decode_checkpoint(bytes, "test.ckpt");
        ADD_FAILURE() << "accepted a checkpoint with " << why;
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), codes::checkpoint_corrupt) << why;
        EXPECT_NE(std::string(e.what()).find("test.ckpt"), std::string::npos) << why;
    }
}

TEST(Crc32, MatchesTheStandardCheckValue) {
    const char* text = "123456789";
    EXPECT_EQ(crc32(reinterpret_cast<const std::byte*>(text), 9), 0xCBF43926u);
    EXPECT_EQ(crc32(nullptr, 0), 0u);
}

TEST(Checkpoint, RoundTripThroughFile) {
    testing::TempDir dir;
    const auto file = dir / "payload.h5.ckpt";
    EXPECT_FALSE(load_checkpoint(file).has_value());
    save_checkpoint(file, sample());
    const auto loaded = load_checkpoint(file);
    ASSERT_TRUE(loaded.has_value());
    EXPECT_EQ(*loaded, sample());

    CheckpointFile empty;
    save_checkpoint(file, empty);
    EXPECT_EQ(*load_checkpoint(file), empty);
}

TEST(Checkpoint, EveryTruncationIsDetected) {
    const auto bytes = encode_checkpoint(sample());
    for (std::size_t keep = 0; keep < bytes.size(); keep += 7) {
        expect_corrupt({bytes.begin(), bytes.begin() + static_cast<std::ptrdiff_t>(keep)},
                       "truncation to " + std::to_string(keep) + " bytes");
    }
}

TEST(Checkpoint, EveryFlippedByteIsDetected) {
    const auto good = encode_checkpoint(sample());
    for (std::size_t i = 0; i < good.size(); i += 5) {
        auto bad = good;
        bad[i] ^= std::byte{0x10};
        expect_corrupt(bad, "byte " + std::to_string(i) + " flipped");
    }
}

TEST(Checkpoint, TrailingGarbageAndWrongMagicAreDetected) {
    auto bytes = encode_checkpoint(sample());
    auto longer = bytes;
    longer.push_back(std::byte{0});
    expect_corrupt(longer, "an extra byte");
    auto other = bytes;
    std::memcpy(other.data(), "HDF5FILE", 8);
    expect_corrupt(other, "a wrong magic");
}

TEST(Checkpoint, TornFileOnDiskIsReportedNotLoaded) {
    testing::TempDir dir;
    const auto file = dir / "payload.h5.ckpt";
    auto bytes = encode_checkpoint(sample());
    bytes.resize(bytes.size() / 2);
    write_file_atomically(file, bytes);
    try {
        load_checkpoint(file);
        ADD_FAILURE() << "a torn checkpoint was loaded";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), codes::checkpoint_corrupt);
        EXPECT_NE(std::string(e.what()).find(file.string()), std::string::npos);
    }
}

}  // namespace
}  // namespace demlab::store
