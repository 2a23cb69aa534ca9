// Crash safety: a child process writes a payload, flushes (a checkpoint), goes on appending and
// creating datasets, and is killed with SIGKILL at varying moments. The parent then resumes with
// the row counts of the checkpoint.
//  - Killed between flushes: reopen must succeed and give back exactly the flushed rows.
//  - Killed while it also flushes again and again (so the kill may land inside a flush): reopen
//    must succeed as well (every flush is all-or-nothing) and give back the checkpoint's rows.
//  - Killed at chosen points inside a flush's commit (store::kill_in_flush): before its
//    journal is written and half-way through applying it; both resume.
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
#include "store/fault_injection.hpp"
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
    for (int it = 0; it < iterations && !::testing::Test::HasFatalFailure(); ++it) {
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
            ADD_FAILURE() << "a kill " << (keep_flushing ? "among" : "between")
                          << " flushes made the partial unusable: " << e.what();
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

// The child spends most of its time inside flushes (one every 173 rows), so most kills land in
// one: before the journal, it took about 90 % of them to a refused partial and a restart of the
// run. Now every one resumes from the checkpoint's rows.
TEST(CrashSafety, SigkillDuringFlushesResumesFromTheLastCheckpoint) {
    int refused = 0, resumed = 0;
    run_kills(true, refused, resumed);
    EXPECT_EQ(refused, 0);
    EXPECT_GE(resumed, 1);
}

// A child that writes two flushes, its second commit's kill point `point` armed (or, with
// `armed` false, only named in the environment); returns its wait status.
int child_with_two_flushes(const std::filesystem::path& final_path, const char* point, bool armed) {
    const pid_t pid = ::fork();
    if (pid < 0) return -1;
    if (pid == 0) {
        if (armed) {
            arm_faults(kill_in_flush(point));
        } else {
            ::setenv("DEMLAB_FAULT_KILL_IN_FLUSH", point, 1);
        }
        try {
            auto w = PayloadWriter::create(final_path, testing::sample_info());
            w.create_table("/profiles/p", kWidth, {"1", "test profile"});
            w.create_table("/timeseries/t", 1, {"1", "test series"});
            w.write_array("/assembly/x", std::vector<double>{1, 2, 3}, {3}, {"D50", "x"});
            for (int row = 0; row < kCheckpointRows; ++row) append(w, row);
            w.flush();  // the first commit with a journal: the checkpoint
            for (int row = kCheckpointRows; row < 3 * kCheckpointRows; ++row) append(w, row);
            w.create_table("/late/t", 3, {"1", "late"});
            w.write_array("/assembly/x", std::vector<double>{4, 5, 6}, {3}, {"D50", "x"});
            w.flush();  // killed in here
        } catch (...) {
            ::_exit(2);
        }
        ::_exit(0);
    }
    int status = 0;
    return ::waitpid(pid, &status, 0) == pid ? status : -1;
}

// A child killed by the fault hook inside its second flush's commit, at `point`.
void kill_inside_second_flush(const std::filesystem::path& final_path, const char* point) {
    const int status = child_with_two_flushes(final_path, point, true);
    ASSERT_TRUE(status != -1 && WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL)
        << "the child was not killed inside its flush (exit status " << WEXITSTATUS(status) << ")";
}

// The kill points are armed by the process itself, never by an inherited environment: an
// inherited DEMLAB_FAULT_KILL_IN_FLUSH=2 killed any process inside its second journalled commit.
TEST(CrashSafety, TheEnvironmentAloneArmsNoKillPoint) {
    testing::TempDir dir;
    const int status = child_with_two_flushes(dir / "unarmed.h5", "2", false);
    EXPECT_TRUE(status != -1 && WIFEXITED(status) && WEXITSTATUS(status) == 0)
        << "the child did not finish its flushes (status " << status << ")";
}

TEST(CrashSafety, KillInsideAFlushResumesFromThePreviousFlush) {
    testing::TempDir dir;
    for (const char* point : {"2", "2:early"}) {
        SCOPED_TRACE(point);
        const auto final_path = dir / (std::string("kill-") + point + ".h5");
        kill_inside_second_flush(final_path, point);
        if (::testing::Test::HasFatalFailure()) return;
        const auto journal = partial_files_for(final_path)[1];
        // Half-way through applying, the file is torn and only the journal can mend it; before
        // the journal was written, the file is still the first flush's.
        EXPECT_EQ(std::filesystem::exists(journal), std::string(point) == "2");
        try {
            auto w = PayloadWriter::reopen(
                final_path, {{"/profiles/p", kCheckpointRows}, {"/timeseries/t", kCheckpointRows}});
            EXPECT_FALSE(std::filesystem::exists(journal));
            EXPECT_EQ(w.rows("/profiles/p"), kCheckpointRows);
            for (int row = kCheckpointRows; row < kCheckpointRows + 10; ++row) append(w, row);
            w.write_array("/assembly/x", std::vector<double>{1, 2, 3}, {3}, {"D50", "x"});
            w.finalize(1.0, kCheckpointRows + 10);
        } catch (const PartialUnusable& e) {
            ADD_FAILURE() << "a kill inside a flush threw the checkpoint away: " << e.what();
            continue;
        }
        verify(final_path);
        EXPECT_FALSE(PayloadReader::open(final_path).has_dataset("/late/t"));
    }
}

}  // namespace
}  // namespace demlab::store
