#pragma once
// The single writer of the catalog. Every change is a task run on the writer thread; tasks that
// arrive together share one transaction (group commit), each inside its own SAVEPOINT so one
// failing task does not undo the others. A caller waiting on a task is released only after the
// transaction holding it has committed, so "202 after commit" holds for every submission.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <exception>
#include <filesystem>
#include <functional>
#include <future>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

#include "catalog/db.hpp"

struct sqlite3;

namespace demlab::server::catalog {

struct WriterOptions {
    std::string synchronous = "FULL";  ///< FULL (default) or NORMAL, see docs/api.md
    int busy_timeout_ms = 5000;
    std::size_t max_batch = 512;  ///< tasks per transaction at most
    /// WAL length (pages) at which the background checkpointer copies the log into the
    /// database; 0 leaves SQLite's own checkpoint inside the committing transaction.
    int checkpoint_pages = 1000;
};

/// How long one synced group transaction took, as the writer thread saw it.
struct CommitTiming {
    double work_s = 0;            ///< the tasks' statements, BEGIN to before COMMIT
    double commit_s = 0;          ///< the COMMIT statement: the WAL append and its fsync
    std::vector<double> waits_s;  ///< per waiting task: from its enqueue to the commit's end
};

class Writer {
  public:
    Writer(const std::filesystem::path& file, WriterOptions options);
    ~Writer();  ///< drains the queue, then joins the thread
    Writer(const Writer&) = delete;
    Writer& operator=(const Writer&) = delete;

    /// Runs `fn` in the next group transaction and waits for its commit. Exceptions thrown by
    /// `fn` (its savepoint is rolled back) or by the commit are rethrown here.
    template <class Fn>
    auto run(Fn&& fn) -> decltype(fn(std::declval<Db&>())) {
        using T = decltype(fn(std::declval<Db&>()));
        auto done = std::make_shared<std::promise<void>>();
        auto fut = done->get_future();
        if constexpr (std::is_void_v<T>) {
            enqueue([f = std::forward<Fn>(fn)](Db& db) { f(db); }, done);
            fut.get();
        } else {
            auto out = std::make_shared<std::optional<T>>();
            enqueue([f = std::forward<Fn>(fn), out](Db& db) { out->emplace(f(db)); }, done);
            fut.get();
            return std::move(**out);
        }
    }

    /// Fire-and-forget task (progress updates, lease renewals); errors are logged and dropped.
    /// A transaction of such tasks only is committed without its own fsync (synchronous=NORMAL
    /// for that commit): it becomes durable with the next synced commit, and nothing waits on it.
    void post(std::function<void(Db&)> fn);

    /// Number of committed transactions and tasks (for metrics and the group-commit test).
    std::uint64_t transactions() const;
    std::uint64_t tasks() const;
    /// Transactions of posted tasks only, committed without an fsync of their own.
    std::uint64_t unsynced_transactions() const;
    /// Called on the writer thread after each synced transaction that released a waiting task
    /// (the disk's fsync floor and what group commit adds to it: demlabd's metrics). An empty
    /// function clears it, waiting for a call in progress.
    void on_synced_commit(std::function<void(const CommitTiming&)> observer);

    /// Checkpoints completed by the background checkpointer.
    std::uint64_t checkpoints() const { return checkpoints_.load(); }

  private:
    struct Task {
        std::function<void(Db&)> fn;
        std::shared_ptr<std::promise<void>> done;  // null for post()
        std::chrono::steady_clock::time_point queued;
    };
    void enqueue(std::function<void(Db&)> fn, std::shared_ptr<std::promise<void>> done);
    void loop();
    static int on_wal_commit(void* self, sqlite3* db, const char* name, int pages);
    void checkpoint_loop(std::filesystem::path file, WriterOptions options);

    std::unique_ptr<Db> db_;
    std::size_t max_batch_;
    mutable std::mutex mu_;
    std::condition_variable cv_;
    std::deque<Task> queue_;
    bool stop_ = false;
    std::uint64_t transactions_ = 0;
    std::uint64_t tasks_ = 0;
    std::uint64_t unsynced_ = 0;
    bool full_sync_;  // configured synchronous=FULL
    std::mutex observer_mu_;
    std::function<void(const CommitTiming&)> observer_;  // guarded by observer_mu_
    std::thread thread_;

    // Checkpoints run on their own connection and thread, so a submission never waits for the
    // WAL to be copied into the database (SQLite's default does it inside the commit that
    // crosses 1,000 pages, which was the submit latency's p99).
    int checkpoint_pages_;
    std::mutex ck_mu_;
    std::condition_variable ck_cv_;
    bool ck_wanted_ = false;
    bool ck_stop_ = false;
    std::atomic<std::uint64_t> checkpoints_{0};
    std::thread checkpointer_;
};

/// A small pool of read-only connections for HTTP handlers.
class ReadPool {
  public:
    ReadPool(std::filesystem::path file, int busy_timeout_ms);
    class Lease {
      public:
        Lease(ReadPool& pool, std::unique_ptr<Db> db) : pool_(pool), db_(std::move(db)) {}
        ~Lease();
        Lease(const Lease&) = delete;
        Db& operator*() { return *db_; }
        Db* operator->() { return db_.get(); }

      private:
        ReadPool& pool_;
        std::unique_ptr<Db> db_;
    };
    Lease acquire();

  private:
    std::filesystem::path file_;
    int busy_timeout_ms_;
    std::mutex mu_;
    std::vector<std::unique_ptr<Db>> free_;
};

}  // namespace demlab::server::catalog
