#include "catalog/writer.hpp"

#include <sqlite3.h>

#include <algorithm>
#include <cstdio>

#include "catalog/migrations.hpp"
#include "common/log.hpp"
#include "spec/codes.hpp"

namespace demlab::server::catalog {

Writer::Writer(const std::filesystem::path& file, WriterOptions options)
    : db_(std::make_unique<Db>(file, Db::Mode::read_write, options.busy_timeout_ms,
                               options.synchronous)),
      max_batch_(options.max_batch),
      full_sync_(options.synchronous == "FULL"),
      checkpoint_pages_(options.checkpoint_pages) {
    migrate(*db_);
    if (checkpoint_pages_ > 0) {
        // Replaces SQLite's automatic checkpoint (the same hook) on the writing connection.
        sqlite3_wal_hook(db_->raw(), &Writer::on_wal_commit, this);
        checkpointer_ = std::thread([this, file, options] { checkpoint_loop(file, options); });
    }
    thread_ = std::thread([this] { loop(); });
}

Writer::~Writer() {
    {
        std::lock_guard lk(mu_);
        stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
    if (checkpointer_.joinable()) {
        {
            std::lock_guard lk(ck_mu_);
            ck_stop_ = true;
        }
        ck_cv_.notify_all();
        checkpointer_.join();
    }
}

int Writer::on_wal_commit(void* self, sqlite3* db, const char* name, int pages) {
    auto* w = static_cast<Writer*>(self);
    if (pages >= 4 * w->checkpoint_pages_) {
        // The log restarts only when the background checkpoint has caught up between two
        // commits; under saturating load (or a long reader) it may not, so bound the log by
        // copying it here, as SQLite would have done at 1x.
        sqlite3_wal_checkpoint_v2(db, name, SQLITE_CHECKPOINT_PASSIVE, nullptr, nullptr);
    } else if (pages >= w->checkpoint_pages_) {
        {
            std::lock_guard lk(w->ck_mu_);
            w->ck_wanted_ = true;
        }
        w->ck_cv_.notify_one();
    }
    return SQLITE_OK;
}

void Writer::checkpoint_loop(std::filesystem::path file, WriterOptions options) {
    std::unique_ptr<Db> db;
    for (;;) {
        {
            std::unique_lock lk(ck_mu_);
            ck_cv_.wait(lk, [&] { return ck_stop_ || ck_wanted_; });
            if (ck_stop_) return;
            ck_wanted_ = false;
        }
        try {
            if (!db) {
                db = std::make_unique<Db>(file, Db::Mode::read_write, options.busy_timeout_ms,
                                          options.synchronous);
            }
            int rc = sqlite3_wal_checkpoint_v2(db->raw(), nullptr, SQLITE_CHECKPOINT_PASSIVE,
                                               nullptr, nullptr);
            if (rc == SQLITE_OK) ++checkpoints_;
            if (rc != SQLITE_OK && rc != SQLITE_BUSY) {
                log::error("catalog.checkpoint_failed", sqlite3_errmsg(db->raw()), {},
                           spec::codes::io_error);
            }
        } catch (const std::exception& e) {
            log::error("catalog.checkpoint_failed", e.what(), {}, spec::codes::io_error);
        }
    }
}

void Writer::enqueue(std::function<void(Db&)> fn, std::shared_ptr<std::promise<void>> done) {
    {
        std::lock_guard lk(mu_);
        queue_.push_back(Task{std::move(fn), std::move(done), std::chrono::steady_clock::now()});
    }
    cv_.notify_one();
}

void Writer::post(std::function<void(Db&)> fn) { enqueue(std::move(fn), nullptr); }

void Writer::on_synced_commit(std::function<void(const CommitTiming&)> observer) {
    std::lock_guard lk(observer_mu_);
    observer_ = std::move(observer);
}

std::uint64_t Writer::transactions() const {
    std::lock_guard lk(mu_);
    return transactions_;
}
std::uint64_t Writer::tasks() const {
    std::lock_guard lk(mu_);
    return tasks_;
}
std::uint64_t Writer::unsynced_transactions() const {
    std::lock_guard lk(mu_);
    return unsynced_;
}

void Writer::loop() {
    for (;;) {
        std::vector<Task> batch;
        {
            std::unique_lock lk(mu_);
            cv_.wait(lk, [&] { return stop_ || !queue_.empty(); });
            if (queue_.empty() && stop_) return;
            while (!queue_.empty() && batch.size() < max_batch_) {
                batch.push_back(std::move(queue_.front()));
                queue_.pop_front();
            }
        }
        std::vector<std::exception_ptr> errors(batch.size());
        std::exception_ptr commit_error;
        std::chrono::steady_clock::time_point committed;
        double commit_s = -1;  // stays negative when the transaction failed
        double work_s = 0;
        // Progress and lease updates alone need no fsync: the next synced commit carries them
        // (the WAL is written in order), and none of them answers a client.
        const bool unsynced = full_sync_ && std::none_of(batch.begin(), batch.end(),
                                                         [](const Task& t) { return t.done; });
        try {
            if (unsynced) db_->exec("PRAGMA synchronous=NORMAL");  // not allowed inside BEGIN
            const auto begun = std::chrono::steady_clock::now();
            db_->exec("BEGIN IMMEDIATE");
            for (std::size_t i = 0; i < batch.size(); ++i) {
                db_->exec("SAVEPOINT task");
                try {
                    batch[i].fn(*db_);
                    db_->exec("RELEASE task");
                } catch (...) {
                    errors[i] = std::current_exception();
                    db_->exec("ROLLBACK TO task");
                    db_->exec("RELEASE task");
                }
            }
            const auto commit_start = std::chrono::steady_clock::now();
            work_s = std::chrono::duration<double>(commit_start - begun).count();
            db_->exec("COMMIT");
            committed = std::chrono::steady_clock::now();
            commit_s = std::chrono::duration<double>(committed - commit_start).count();
        } catch (...) {
            commit_error = std::current_exception();
            try {
                db_->exec("ROLLBACK");
            } catch (...) {
            }
        }
        if (unsynced) {
            try {
                db_->exec("PRAGMA synchronous=FULL");
            } catch (const std::exception& ex) {
                // Left at NORMAL the next submission would be acknowledged before its fsync.
                log::error("catalog.synchronous_restore_failed", ex.what(), {},
                           spec::codes::io_error);
                std::terminate();
            }
        }
        {
            std::lock_guard lk(mu_);
            ++transactions_;
            tasks_ += batch.size();
            if (unsynced) ++unsynced_;
        }

        for (std::size_t i = 0; i < batch.size(); ++i) {
            std::exception_ptr e = commit_error ? commit_error : errors[i];
            if (batch[i].done) {
                if (e) {
                    batch[i].done->set_exception(e);
                } else {
                    batch[i].done->set_value();
                }
            } else if (e) {
                try {
                    std::rethrow_exception(e);
                } catch (const std::exception& ex) {
                    log::error("catalog.write_failed", ex.what(), {}, spec::codes::io_error);
                }
            }
        }
        // After the releases, so that the clients' answers do not wait for the metrics; under
        // the observer's lock, so that clearing it waits for a call in progress.
        std::lock_guard observing(observer_mu_);
        if (observer_ && !unsynced && commit_s >= 0) {
            CommitTiming timing;
            timing.commit_s = commit_s;
            timing.work_s = work_s;
            for (const Task& t : batch) {
                if (t.done)
                    timing.waits_s.push_back(
                        std::chrono::duration<double>(committed - t.queued).count());
            }
            if (!timing.waits_s.empty()) observer_(timing);
        }
    }
}

ReadPool::ReadPool(std::filesystem::path file, int busy_timeout_ms)
    : file_(std::move(file)), busy_timeout_ms_(busy_timeout_ms) {}

ReadPool::Lease ReadPool::acquire() {
    {
        std::lock_guard lk(mu_);
        if (!free_.empty()) {
            auto db = std::move(free_.back());
            free_.pop_back();
            return Lease(*this, std::move(db));
        }
    }
    return Lease(*this, std::make_unique<Db>(file_, Db::Mode::read_only, busy_timeout_ms_));
}

ReadPool::Lease::~Lease() {
    if (!db_) return;
    std::lock_guard lk(pool_.mu_);
    if (pool_.free_.size() < 64) pool_.free_.push_back(std::move(db_));
}

}  // namespace demlab::server::catalog
