// Crash safety: a child process writes a payload, flushes (a checkpoint), goes on appending and
// creating datasets, and is killed with SIGKILL at varying moments. The parent then resumes with
// the row counts of the checkpoint.
//  - Killed between flushes: reopen must succeed and give back exactly the flushed rows.
//  - Killed while it also flushes again and again (so the kill may land inside a flush): reopen
//    may refuse the file (PartialUnusable: the caller restarts), but must never hand back rows
//    that differ from what was written.
// DEMLAB_CRASH_ITERATIONS=N runs N kill points per test instead of the default few (stress runs).

#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <iostream>
#include <thread>

#include "store/error.hpp"
#include "store/payload_reader.hpp"
#include "store/payload_writer.hpp"
#include "temp_dir.hpp"

namespace demlab::store {
namespace {

constexpr int kCheckpointRows = 1000;
constexpr int kWidth = 8;
constexpr int kMaxRowsAfterCheckpoint = 60000;  // bounds the file if the kill comes late

double value(int row, int col) { return row * 16.0 + col + 0.125; }

void append(PayloadWriter& w, int row) {
    std::vector<double> r(kWidth);
    for (int c = 0; c < kWidth; ++c) r[static_cast<std::size_t>(c)] = value(row, c);
    w.append_row("/profiles/p", r);
    w.append_row("/timeseries/t", std::span<const double>(r.data(), 1));
}

// Runs in the forked child; never returns.
[[noreturn]] void child(const std::filesystem::path& final_path, int ready_fd, bool keep_flushing) {
    try {
        auto w = PayloadWriter::create(final_path, testing::sample_info());
        w.create_table("/profiles/p", kWidth, {"1", "test profile"});
        w.create_table("/timeseries/t", 1, {"1", "test series"});
        w.write_array("/assembly/x", std::vector<double>{1, 2, 3}, {3}, {"D50", "x"});
        for (int row = 0; row < kCheckpointRows; ++row) append(w, row);
        w.flush();
        const char ok = 'F';
        if (::write(ready_fd, &ok, 1) != 1) ::_exit(3);
        for (int row = kCheckpointRows; row < kCheckpointRows + kMaxRowsAfterCheckpoint; ++row) {
            append(w, row);
            if (row % 97 == 0) {
                w.write_array("/snapshots/" + std::to_string(row) + "/x",
                              std::vector<double>(50, row), {50}, {"D50", "x"});
            }
            if (row % 331 == 0) w.create_table("/late/t" + std::to_string(row), 3, {"1", "late"});
            if (keep_flushing && row % 173 == 0) w.flush();
        }
        w.flush();
    } catch (...) {
        ::_exit(2);
    }
    ::pause();  // wait for the SIGKILL
    ::_exit(0);
}

void verify(const std::filesystem::path& final_path) {
    const auto r = PayloadReader::open(final_path);
    ASSERT_TRUE(r.complete());
    const auto p = r.read("/profiles/p");
    ASSERT_EQ(p.dims, (std::vector<hsize_t>{kCheckpointRows + 10, kWidth}));
    for (int row = 0; row < kCheckpointRows + 10; ++row) {
        for (int c = 0; c < kWidth; ++c) {
            ASSERT_EQ(p.data[static_cast<std::size_t>(row * kWidth + c)], value(row, c))
                << "row " << row << " col " << c;
        }
    }
    const auto t = r.read("/timeseries/t");
    ASSERT_EQ(t.data.size(), static_cast<std::size_t>(kCheckpointRows + 10));
    for (int row = 0; row < kCheckpointRows + 10; ++row) {
        ASSERT_EQ(t.data[static_cast<std::size_t>(row)], value(row, 0));
    }
    EXPECT_EQ(r.read("/assembly/x").data, (std::vector<double>{1, 2, 3}));
}

// Counts in `refused` the iterations that ended in PartialUnusable and in `resumed` those whose
// partial was reopened, appended to and verified.
void run_kills(bool keep_flushing, int& refused, int& resumed) {
    int iterations = 6;
    if (const char* env = std::getenv("DEMLAB_CRASH_ITERATIONS")) iterations = std::atoi(env);
    // A run with no kill point tests nothing.
    ASSERT_GE(iterations, 1) << "DEMLAB_CRASH_ITERATIONS must be at least 1";
    testing::TempDir dir;
    refused = resumed = 0;
    // Kills that land in a flush refuse the partial by design; go on (up to 40 kill points) until
    // one has landed between flushes, so that resuming is tested too.
    for (int it = 0;
         (it < iterations || (resumed == 0 && it < 40)) && !::testing::Test::HasFatalFailure();
         ++it) {
        SCOPED_TRACE("iteration " + std::to_string(it));
        const auto final_path = dir / ("crash" + std::to_string(it) + ".h5");
        int fds[2];
        ASSERT_EQ(::pipe(fds), 0);
        const pid_t pid = ::fork();
        ASSERT_GE(pid, 0);
        if (pid == 0) {
            ::close(fds[0]);
            child(final_path, fds[1], keep_flushing);
        }
        ::close(fds[1]);
        char ok = 0;
        ASSERT_EQ(::read(fds[0], &ok, 1), 1) << "child failed before its first flush";
        ::close(fds[0]);
        // Kill points spread from "immediately" to ~20 ms into the post-checkpoint work.
        std::this_thread::sleep_for(std::chrono::microseconds((it * 7919) % 20000));
        ASSERT_EQ(::kill(pid, SIGKILL), 0);
        int status = 0;
        ASSERT_EQ(::waitpid(pid, &status, 0), pid);
        ASSERT_TRUE(WIFSIGNALED(status)) << "child exited with " << WEXITSTATUS(status);

        try {
            auto w = PayloadWriter::reopen(
                final_path, {{"/profiles/p", kCheckpointRows}, {"/timeseries/t", kCheckpointRows}});
            EXPECT_EQ(w.rows("/profiles/p"), kCheckpointRows);
            for (int row = kCheckpointRows; row < kCheckpointRows + 10; ++row) append(w, row);
            w.finalize(1.0, kCheckpointRows + 10);
        } catch (const PartialUnusable& e) {
            EXPECT_TRUE(keep_flushing)
                << "a kill between flushes made the partial unusable: " << e.what();
            ++refused;
            std::filesystem::remove(partial_path_for(final_path));
            continue;
        }
        verify(final_path);
        ++resumed;
        std::filesystem::remove(final_path);
    }
}

TEST(CrashSafety, SigkillBetweenFlushesKeepsFlushedRows) {
    int refused = 0, resumed = 0;
    run_kills(false, refused, resumed);
    EXPECT_EQ(refused, 0);
    EXPECT_GE(resumed, 1) << "no kill was followed by a resume: the test saw nothing";
}

// Every kill ends either in a refused partial (torn by a flush, restart needed) or in a resumed
// and verified one; at least one must resume, or a reader that refused everything would pass.
TEST(CrashSafety, SigkillDuringFlushesNeverGivesWrongRows) {
    int refused = 0, resumed = 0;
    run_kills(true, refused, resumed);
    std::cout << "[ info     ] partial refused (restart needed) after " << refused << " kills, "
              << resumed << " resumed\n";
    EXPECT_GE(resumed, 1) << "every kill was refused: nothing about resuming was tested";
}

}  // namespace
}  // namespace demlab::store
