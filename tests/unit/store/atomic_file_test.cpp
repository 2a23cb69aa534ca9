#include "store/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>

#include "store/error.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

std::vector<std::byte> bytes_of(const std::string& s) {
    std::vector<std::byte> out(s.size());
    std::memcpy(out.data(), s.data(), s.size());
    return out;
}

TEST(AtomicFile, WritesReplacesAndReadsBack) {
    testing::TempDir dir;
    const auto file = dir / "a.bin";
    write_file_atomically(file, bytes_of("first version"));
    EXPECT_EQ(read_file(file), bytes_of("first version"));
    write_file_atomically(file, bytes_of("second"));
    EXPECT_EQ(read_file(file), bytes_of("second"));
    // No temporary files are left behind.
    int entries = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
        (void)e;
        ++entries;
    }
    EXPECT_EQ(entries, 1);
}

TEST(AtomicFile, EmptyAndBinaryContent) {
    testing::TempDir dir;
    const auto file = dir / "b.bin";
    write_file_atomically(file, {});
    EXPECT_TRUE(read_file(file).empty());
    std::vector<std::byte> all(70000);
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = std::byte(i * 31 % 256);
    write_file_atomically(file, all);
    EXPECT_EQ(read_file(file), all);
}

// Its durability is what tests/service/powercut checks; here, that it creates like
// create_directories and accepts what exists.
TEST(AtomicFile, CreatesDirectoriesDurably) {
    testing::TempDir dir;
    create_directories_durably(dir / "a" / "b" / "c");
    EXPECT_TRUE(std::filesystem::is_directory(dir / "a" / "b" / "c"));
    create_directories_durably(dir / "a" / "b" / "c");  // exists: only synced
    create_directories_durably(dir.path() / "a" / "d/");
    EXPECT_TRUE(std::filesystem::is_directory(dir / "a" / "d"));
    write_file_atomically(dir / "a" / "f", bytes_of("x"));
    EXPECT_THROW(create_directories_durably(dir / "a" / "f" / "g"), std::exception);
}

TEST(AtomicFile, ErrorsNameThePath) {
    testing::TempDir dir;
    const auto missing = dir / "no" / "such" / "dir" / "f.bin";
    try {
        write_file_atomically(missing, bytes_of("x"));
        ADD_FAILURE() << "write into a missing directory succeeded";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), codes::io);
        EXPECT_NE(std::string(e.what()).find((dir / "no").string()), std::string::npos);
    }
    try {
        read_file(dir / "absent.bin");
        ADD_FAILURE() << "read of a missing file succeeded";
    } catch (const Error& e) {
        EXPECT_EQ(e.code(), codes::io);
        EXPECT_NE(std::string(e.what()).find("absent.bin"), std::string::npos);
    }
}

// Temporaries a killed write left are removed when their writer is dead and they predate the
// cut-off; a live writer's, a newer one and a name of another shape stay.
TEST(AtomicFile, StaleTemporariesOfDeadWritersAreRemoved) {
    testing::TempDir dir;
    const pid_t child = ::fork();
    if (child == 0) ::_exit(0);
    int status = 0;
    ::waitpid(child, &status, 0);  // its pid is now no process's
    const std::string dead = std::to_string(child), alive = std::to_string(::getpid());
    const auto stale = dir / ("a.ckpt.tmp." + dead + ".0");
    const auto newer = dir / ("b.ckpt.tmp." + dead + ".1");
    const std::vector<std::filesystem::path> kept = {newer, dir / ("c.ckpt.tmp." + alive + ".2"),
                                                     dir / "d.tmp.x.3", dir / "e.ckpt"};
    for (const auto& p : kept) std::ofstream(p) << "x";
    std::ofstream(stale) << "x";
    const auto cutoff = std::filesystem::file_time_type::clock::now();
    std::filesystem::last_write_time(stale, cutoff - std::chrono::seconds(5));
    std::filesystem::last_write_time(newer, cutoff + std::chrono::seconds(5));
    for (const auto& p : kept)
        if (p != newer) std::filesystem::last_write_time(p, cutoff - std::chrono::seconds(5));
    EXPECT_EQ(remove_stale_temporaries(dir.path(), cutoff),
              std::vector<std::filesystem::path>{stale});
    for (const auto& p : kept) EXPECT_TRUE(std::filesystem::exists(p)) << p;
}

}  // namespace
}  // namespace demlab::store
