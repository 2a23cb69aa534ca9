#include "store/file_lock.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <stdexcept>
#include <thread>

#include "temp_dir.hpp"

namespace demlab::store {
namespace {

using namespace std::chrono_literals;

// A waiter polls while the lock is held, wins it once the holder lets go (the holder removed
// the file: the waiter must not keep a lock on the removed file), and the file goes with the
// last holder.
TEST(FileLock, AWaiterGetsTheLockAfterItsHolderAndNoFileStays) {
    testing::TempDir dir;
    const auto path = dir / "p.lock";
    std::optional<FileLock> held = FileLock::acquire(path, {});
    EXPECT_TRUE(std::filesystem::exists(path));
    EXPECT_FALSE(FileLock::try_acquire(path).has_value()) << "two holders at once";
    std::atomic<int> polls{0};
    std::atomic<bool> won{false};
    std::thread waiter([&] {
        const FileLock mine = FileLock::acquire(
            path, [&] { ++polls; }, 5ms);
        won = true;
        EXPECT_FALSE(FileLock::try_acquire(path).has_value()) << "the waiter holds a removed file";
    });
    while (polls.load() < 3) std::this_thread::sleep_for(1ms);
    EXPECT_FALSE(won.load());
    held.reset();
    waiter.join();
    EXPECT_TRUE(won.load());
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_TRUE(FileLock::try_acquire(path).has_value());
}

// What the waiting callback throws (a cancel) ends the wait, and the lock stays its holder's.
TEST(FileLock, TheWaitingCallbackCanAbandonTheWait) {
    testing::TempDir dir;
    const auto path = dir / "p.lock";
    const FileLock held = FileLock::acquire(path, {});
    EXPECT_THROW(FileLock::acquire(
                     path, [] { throw std::runtime_error("cancelled"); }, 1ms),
                 std::runtime_error);
    EXPECT_FALSE(FileLock::try_acquire(path).has_value());
}

}  // namespace
}  // namespace demlab::store
