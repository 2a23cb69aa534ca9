// The catalog: migrations, submission, claims (fair share, priority), fencing, recovery,
// cancel, group commit.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <future>
#include <map>
#include <mutex>
#include <thread>
#include <vector>

#include "catalog/catalog.hpp"
#include "catalog/db.hpp"
#include "catalog/migrations.hpp"
#include "catalog/writer.hpp"
#include "common/sha256.hpp"
#include "jobs/index_fields.hpp"
#include "spec/canonical.hpp"
#include "test_util.hpp"

using namespace demlab::server;
namespace fs = std::filesystem;
using demlab::test::TempDir;
using demlab::test::tiny_spec;

namespace {

catalog::SubmitRequest one_job(const std::string& owner, int seed, int priority = 0) {
    catalog::SubmitRequest r;
    r.owner = owner;
    catalog::NewJob j;
    j.canonical_spec = tiny_spec(seed);
    j.spec_hash = sha256_hex(j.canonical_spec.dump());
    j.index = jobs::index_fields(demlab::spec::canonicalize_experiment(j.canonical_spec));
    j.priority = priority;
    r.jobs.push_back(j);
    r.body_sha256 = j.spec_hash;
    r.make_response = [](const std::vector<std::string>& ids, const std::optional<std::string>&,
                         const std::optional<std::string>& existing) {
        return catalog::StoredResponse{existing ? 200 : 202, existing ? *existing : ids.at(0),
                                       "/v1/jobs/" + (existing ? *existing : ids.at(0))};
    };
    return r;
}

std::string submit(catalog::Catalog& c, const std::string& owner, int seed, int priority = 0) {
    auto out = c.submit(one_job(owner, seed, priority));
    EXPECT_EQ(out.kind, catalog::SubmitOutcome::Kind::created);
    return out.job_ids.at(0);
}

/// The trigger-kept queued_counts against a count of the jobs table, owner by owner.
void expect_queued_counts_match(catalog::Db& db) {
    std::map<std::string, std::int64_t> kept, counted;
    auto k = db.prepare("SELECT owner, n FROM queued_counts WHERE n != 0");
    while (k.step()) kept[k.text(0)] = k.i64(1);
    auto c = db.prepare("SELECT owner, count(*) FROM jobs WHERE state='queued' GROUP BY owner");
    while (c.step()) counted[c.text(0)] = c.i64(1);
    EXPECT_EQ(kept, counted);
}

void expect_queued_counts_match(catalog::Catalog& c) {
    c.writer().run([](catalog::Db& db) { expect_queued_counts_match(db); });
}

}  // namespace

TEST(Migrations, CreateCurrentSchemaAndAreIdempotent) {
    TempDir d;
    catalog::Db db(d.path() / "c.sqlite", catalog::Db::Mode::read_write, 1000);
    EXPECT_EQ(catalog::schema_version(db), 0);
    int v = catalog::migrate(db);
    EXPECT_EQ(v, static_cast<int>(catalog::migrations().size()));
    EXPECT_EQ(catalog::schema_version(db), v);
    EXPECT_EQ(catalog::migrate(db), v);  // re-running applies nothing
    auto s = db.prepare(
        "SELECT count(*) FROM sqlite_master WHERE type='table' AND name IN "
        "('jobs','attempts','events','campaigns','users','idempotency','results',"
        "'assemblies','meta')");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.i64(0), 9);
    auto wal = db.prepare("PRAGMA journal_mode");
    ASSERT_TRUE(wal.step());
    EXPECT_EQ(wal.text(0), "wal");
}

TEST(Migrations, RefuseNewerSchema) {
    TempDir d;
    catalog::Db db(d.path() / "c.sqlite", catalog::Db::Mode::read_write, 1000);
    catalog::migrate(db);
    db.exec("UPDATE schema_version SET version=999");
    EXPECT_THROW(catalog::migrate(db), catalog::DbError);
}

TEST(Migrations, QueuedCountsStartFromTheExistingQueue) {
    TempDir d;
    catalog::Db db(d.path() / "c.sqlite", catalog::Db::Mode::read_write, 1000);
    catalog::schema_version(db);
    for (int v = 1; v <= 3; ++v) db.exec(catalog::migrations()[static_cast<std::size_t>(v - 1)]);
    db.exec("INSERT INTO schema_version(version) VALUES (3)");
    int seq = 0;
    for (const char* row : {"'alice','queued'", "'alice','queued'", "'alice','running'",
                            "'bob','queued'", "'carol','succeeded'"}) {
        db.exec(std::string("INSERT INTO jobs(id, owner, state, spec, spec_hash, created_at, "
                            "updated_at) VALUES ('j") +
                std::to_string(++seq) + "'," + row + ",'{}','h',0,0)");
    }
    catalog::migrate(db);
    expect_queued_counts_match(db);
    auto s = db.prepare("SELECT n FROM queued_counts WHERE owner='alice'");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.i64(0), 2);
}

TEST(Catalog, QueuedCountsFollowEveryStateChange) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string a1 = submit(c, "alice", 1);
    std::string a2 = submit(c, "alice", 2);
    submit(c, "alice", 3);
    std::string b1 = submit(c, "bob", 4);
    expect_queued_counts_match(c);
    EXPECT_EQ(c.request_cancel(a2, "alice", false), catalog::CancelOutcome::cancelled);
    expect_queued_counts_match(c);
    auto first = c.claim_next("boot1", 10000);  // queued -> running
    auto second = c.claim_next("boot1", 10000);
    ASSERT_TRUE(first && second);
    expect_queued_counts_match(c);
    // running -> queued (a retried system error), then a crash requeues the other.
    EXPECT_TRUE(c.finish_failure(first->job.id, first->attempt, "demlab.system.io", "system",
                                 "disk", true, 3));
    expect_queued_counts_match(c);
    EXPECT_EQ(c.recover("boot2", 3).requeued, 1);
    expect_queued_counts_match(c);
    while (auto cl = c.claim_next("boot2", 10000)) {
        catalog::ResultRow r;
        r.payload_path = std::string(1, 'p');  // not = "p": a false -Wrestrict in GCC 12
        r.payload_sha256 = "0";
        EXPECT_TRUE(c.finish_success(cl->job.id, cl->attempt, r));
        expect_queued_counts_match(c);
    }
    EXPECT_EQ(c.get_job(a1)->state, "succeeded");
    EXPECT_EQ(c.get_job(b1)->state, "succeeded");
    // An empty queue leaves zero rows behind, which the scheduler skips.
    c.writer().run([](catalog::Db& db) {
        auto s = db.prepare("SELECT count(*) FROM queued_counts WHERE n != 0");
        ASSERT_TRUE(s.step());
        EXPECT_EQ(s.i64(0), 0);
    });
}

TEST(Db, ReusedStatementsStartClean) {
    TempDir d;
    catalog::Db db(d.path() / "c.sqlite", catalog::Db::Mode::read_write, 1000);
    db.exec("CREATE TABLE t(x)");
    db.exec("INSERT INTO t VALUES (1), (2)");
    const char* sql = "SELECT count(*) FROM t WHERE x=?";
    {
        auto s = db.prepare(sql);
        s.bind(1, 1);
        ASSERT_TRUE(s.step());
        EXPECT_EQ(s.i64(0), 1);
    }  // handed back mid-result: reset and unbound
    {
        auto s = db.prepare(sql);
        ASSERT_TRUE(s.step());
        EXPECT_EQ(s.i64(0), 0) << "a cached statement kept its old binding";
        // The same text twice at once: the second gets its own statement.
        auto inner = db.prepare(sql);
        inner.bind(1, 2);
        ASSERT_TRUE(inner.step());
        EXPECT_EQ(inner.i64(0), 1);
    }
    // A handed-back statement holds no read transaction: a second connection can write and
    // checkpoint, and this one sees the new row.
    catalog::Db other(d.path() / "c.sqlite", catalog::Db::Mode::read_write, 1000);
    other.exec("INSERT INTO t VALUES (2)");
    other.exec("PRAGMA wal_checkpoint(TRUNCATE)");
    auto s = db.prepare(sql);
    s.bind(1, 2);
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.i64(0), 2);
}

TEST(Catalog, SubmitCommitsRowWithIndexFields) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string id = submit(c, "alice", 1);
    auto j = c.get_job(id);
    ASSERT_TRUE(j);
    EXPECT_EQ(j->state, "queued");
    EXPECT_EQ(j->owner, "alice");
    EXPECT_EQ(j->index.series, "III");
    EXPECT_EQ(j->index.n, 8);
    EXPECT_EQ(j->index.seed, 1);
    auto ev = c.events_after(id, 0, 10);
    ASSERT_EQ(ev.size(), 1u);
    EXPECT_EQ(ev[0].type, "state");
}

TEST(Catalog, IdempotencyReplayAndConflict) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    auto req = one_job("alice", 1);
    req.idempotency_key = "k1";
    auto first = c.submit(req);
    ASSERT_EQ(first.kind, catalog::SubmitOutcome::Kind::created);
    auto again = c.submit(req);
    EXPECT_EQ(again.kind, catalog::SubmitOutcome::Kind::replayed);
    EXPECT_EQ(again.response.body, first.response.body);
    EXPECT_EQ(again.response.status, first.response.status);
    auto other = one_job("alice", 2);
    other.idempotency_key = "k1";
    EXPECT_EQ(c.submit(other).kind, catalog::SubmitOutcome::Kind::idempotency_conflict);
    // Keys are scoped per owner.
    auto bob = one_job("bob", 2);
    bob.idempotency_key = "k1";
    EXPECT_EQ(c.submit(bob).kind, catalog::SubmitOutcome::Kind::created);
    EXPECT_EQ(c.list_jobs({}).size(), 2u);
}

TEST(Catalog, QueueCapPerUser) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    for (int i = 0; i < 3; ++i) {
        auto r = one_job("alice", i);
        r.max_queued_per_user = 3;
        EXPECT_EQ(c.submit(r).kind, catalog::SubmitOutcome::Kind::created);
    }
    auto r = one_job("alice", 9);
    r.max_queued_per_user = 3;
    auto out = c.submit(r);
    EXPECT_EQ(out.kind, catalog::SubmitOutcome::Kind::queue_full);
    EXPECT_EQ(out.queued_now, 3);
    auto b = one_job("bob", 9);
    b.max_queued_per_user = 3;
    EXPECT_EQ(c.submit(b).kind, catalog::SubmitOutcome::Kind::created);
}

TEST(Catalog, FairShareRoundRobinThenPriority) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string a1 = submit(c, "alice", 1);
    std::string a2 = submit(c, "alice", 2);
    std::string a3 = submit(c, "alice", 3, /*priority=*/5);
    std::string b1 = submit(c, "bob", 4);
    std::vector<std::string> order;
    while (auto cl = c.claim_next("boot", 10000)) order.push_back(cl->job.id);
    // alice (her priority-5 job first), bob, then alice's remaining jobs by age.
    EXPECT_EQ(order, (std::vector<std::string>{a3, b1, a1, a2}));
}

TEST(Catalog, FencingStopsStaleAttempts) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string id = submit(c, "alice", 1);
    auto cl = c.claim_next("boot1", 10000);
    ASSERT_TRUE(cl);
    EXPECT_EQ(cl->attempt, 1);
    // The daemon dies; the next boot requeues; a second attempt starts.
    auto rep = c.recover("boot2", 3);
    EXPECT_EQ(rep.requeued, 1);
    auto cl2 = c.claim_next("boot2", 10000);
    ASSERT_TRUE(cl2);
    EXPECT_EQ(cl2->attempt, 2);
    catalog::ResultRow r;
    r.payload_path = "payloads/x.h5";
    r.payload_sha256 = "00";
    EXPECT_FALSE(c.finish_success(id, 1, r));  // the stale attempt cannot finish the job
    EXPECT_TRUE(c.finish_success(id, 2, r));
    EXPECT_FALSE(c.finish_success(id, 2, r));  // and nothing runs twice to completion
    auto j = c.get_job(id);
    EXPECT_EQ(j->state, "succeeded");
    EXPECT_EQ(j->attempts, 2);
}

TEST(Catalog, RecoveryCancelsCancellingAndFailsAfterMaxAttempts) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string a = submit(c, "alice", 1);
    std::string b = submit(c, "bob", 2);
    ASSERT_TRUE(c.claim_next("boot1", 1000));
    ASSERT_TRUE(c.claim_next("boot1", 1000));
    EXPECT_EQ(c.request_cancel(a, "alice", false), catalog::CancelOutcome::cancelling);
    // A restart costs the job nothing, however often; a fault of its worker is charged.
    auto rep = c.recover("boot2", /*max_attempts=*/1);
    EXPECT_EQ(rep.cancelled, 1);
    EXPECT_EQ(rep.failed, 0);
    EXPECT_EQ(rep.requeued, 1);
    EXPECT_EQ(c.get_job(a)->state, "cancelled");
    EXPECT_EQ(c.get_job(b)->state, "queued");
    ASSERT_TRUE(c.claim_next("boot2", 1000));
    rep = c.recover("boot3", /*max_attempts=*/1, {b});
    EXPECT_EQ(rep.failed, 1);
    auto jb = c.get_job(b);
    EXPECT_EQ(jb->state, "failed");
    EXPECT_EQ(jb->error_code, "demlab.system.007");
    EXPECT_EQ(jb->error_kind, "system");
}

// The crash budget counts what the job did (system errors, faults of its worker), never the
// daemon's stops: kill -9 and drains between them are free.
TEST(Catalog, OnlyTheJobsOwnFailuresUseUpItsAttempts) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    const std::string id = submit(c, "alice", 1);
    int boot = 0;
    // Built with += : GCC 12 warns falsely (-Wrestrict) on "literal" + std::to_string(...).
    const auto boot_id = [&] {
        std::string b = "boot";
        b += std::to_string(boot);
        return b;
    };
    const auto restart = [&] {
        ++boot;
        c.recover(boot_id(), 2);
    };
    for (int i = 0; i < 5; ++i) {  // five kill -9 mid-run
        ASSERT_TRUE(c.claim_next(boot_id(), 1000));
        restart();
        ASSERT_EQ(c.get_job(id)->state, "queued") << "restart " << i;
    }
    auto cl = c.claim_next(boot_id(), 1000);
    ASSERT_TRUE(cl);
    EXPECT_TRUE(c.requeue_interrupted(id, cl->attempt, "daemon shutdown"));  // a drain
    cl = c.claim_next(boot_id(), 1000);
    ASSERT_TRUE(cl);
    c.finish_failure(id, cl->attempt, "demlab.system.002", "system", "disk", true, 2);
    EXPECT_EQ(c.get_job(id)->state, "queued");  // first charged attempt of two
    cl = c.claim_next(boot_id(), 1000);
    ASSERT_TRUE(cl);
    restart();  // and another restart in between
    cl = c.claim_next(boot_id(), 1000);
    ASSERT_TRUE(cl);
    c.finish_failure(id, cl->attempt, "demlab.system.002", "system", "disk", true, 2);
    const auto j = c.get_job(id);
    EXPECT_EQ(j->state, "failed");
    EXPECT_EQ(j->attempts, 9);
}

TEST(Catalog, CancelRules) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string a = submit(c, "alice", 1);
    EXPECT_EQ(c.request_cancel(a, "bob", false), catalog::CancelOutcome::forbidden);
    EXPECT_EQ(c.request_cancel("nope", "bob", false), catalog::CancelOutcome::not_found);
    EXPECT_EQ(c.request_cancel(a, "alice", false), catalog::CancelOutcome::cancelled);
    EXPECT_EQ(c.request_cancel(a, "alice", false), catalog::CancelOutcome::already);
    EXPECT_FALSE(c.claim_next("boot", 1000));  // a cancelled job never runs
    std::string b = submit(c, "bob", 2);
    auto cl = c.claim_next("boot", 1000);
    catalog::ResultRow r;
    r.payload_path = "p";
    r.payload_sha256 = "0";
    ASSERT_TRUE(c.finish_success(b, cl->attempt, r));
    EXPECT_EQ(c.request_cancel(b, "admin", true), catalog::CancelOutcome::conflict);
}

TEST(Catalog, SystemErrorsRetryUserErrorsDoNot) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::string id = submit(c, "alice", 1);
    for (int attempt = 1; attempt <= 2; ++attempt) {
        auto cl = c.claim_next("boot", 1000);
        ASSERT_TRUE(cl);
        EXPECT_TRUE(
            c.finish_failure(id, cl->attempt, "demlab.system.io", "system", "disk", true, 3));
        EXPECT_EQ(c.get_job(id)->state, "queued");
    }
    auto cl = c.claim_next("boot", 1000);
    EXPECT_TRUE(c.finish_failure(id, cl->attempt, "demlab.system.io", "system", "disk", true, 3));
    EXPECT_EQ(c.get_job(id)->state, "failed");  // third attempt was the last
    EXPECT_EQ(c.get_job(id)->attempts, 3);

    std::string u = submit(c, "alice", 2);
    auto cu = c.claim_next("boot", 1000);
    EXPECT_TRUE(c.finish_failure(u, cu->attempt, "demlab.run.unstable", "user", "NaN", false, 3));
    EXPECT_EQ(c.get_job(u)->state, "failed");
    EXPECT_EQ(c.get_job(u)->attempts, 1);
}

TEST(Catalog, GroupCommitBatchesConcurrentSubmissions) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    auto tx0 = c.writer().transactions();
    std::vector<std::thread> threads;
    for (int t = 0; t < 16; ++t) {
        threads.emplace_back([&, t] {
            // (Not "u" + to_string(t): GCC 12 -O2 reports a false -Wrestrict on it.)
            std::string owner = std::to_string(t);
            owner.insert(0, 1, 'u');
            for (int i = 0; i < 20; ++i) submit(c, owner, t * 100 + i);
        });
    }
    for (auto& th : threads) th.join();
    catalog::JobFilter all;
    all.limit = 1000;
    EXPECT_EQ(c.list_jobs(all).size(), 320u);
    auto tx = c.writer().transactions() - tx0;
    EXPECT_LT(tx, 320u) << "submissions were not grouped into shared transactions";
}

TEST(Writer, CheckpointsInTheBackgroundKeepTheLogShort) {
    TempDir d;
    const auto file = d.path() / "c.sqlite";
    catalog::WriterOptions o;
    o.checkpoint_pages = 20;
    {
        catalog::Writer w(file, o);
        w.run([](catalog::Db& db) { db.exec("CREATE TABLE t(x TEXT)"); });
        for (int i = 0; i < 300; ++i) {
            w.run([](catalog::Db& db) {
                db.prepare("INSERT INTO t VALUES (?)").bind(1, std::string(3000, 'x')).run();
            });
        }
        EXPECT_GT(w.checkpoints(), 0u) << "the checkpointer thread never ran";
        // Without checkpoints these 300 commits leave a 3.7 MB log. With them it restarts
        // whenever the checkpointer has caught up, and past 4 x 20 pages the writer checkpoints
        // inline; 0.3-0.45 MB was seen here.
        EXPECT_LT(fs::file_size(fs::path(file.string() + "-wal")), 800u * 1024u);
    }
    catalog::Db db(file, catalog::Db::Mode::read_only, 1000);
    auto s = db.prepare("SELECT count(*) FROM t");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.i64(0), 300);
}

TEST(Writer, PostedOnlyTransactionsSkipTheirFsyncAndSubmissionsKeepIt) {
    TempDir d;
    catalog::Writer w(d.path() / "c.sqlite", {});
    auto level = [](catalog::Db& db) {
        auto s = db.prepare("PRAGMA synchronous");
        return s.step() ? s.i64(0) : -1;
    };
    w.run([](catalog::Db& db) { db.exec("CREATE TABLE t(x INTEGER)"); });
    std::promise<std::int64_t> seen;
    w.post([](catalog::Db& db) { db.exec("INSERT INTO t VALUES (1)"); });
    w.post([&](catalog::Db& db) { seen.set_value(level(db)); });
    EXPECT_EQ(seen.get_future().get(), 1) << "a posted-only transaction ran at FULL";
    // A task that a caller waits on always commits at FULL (2), whatever ran before it.
    EXPECT_EQ(w.run(level), 2);
    EXPECT_GE(w.unsynced_transactions(), 1u);
    EXPECT_EQ(w.run([](catalog::Db& db) {
        auto s = db.prepare("SELECT count(*) FROM t");
        return s.step() ? s.i64(0) : -1;
    }),
              1);
}

// The observer sees each synced transaction that released a waiting caller, with one wait per
// such caller, each at least the transaction itself; transactions of posted tasks only are not
// synced and not reported; a cleared observer is not called again. (It is called after the
// callers are released, so the test waits for the reports.)
TEST(Writer, ReportsEachSyncedCommitAndTheWaitsItReleased) {
    TempDir d;
    catalog::Writer w(d.path() / "c.sqlite", {});
    std::mutex mu;
    std::vector<catalog::CommitTiming> seen;
    auto waits_seen = [&] {
        std::lock_guard lk(mu);
        std::size_t n = 0;
        for (const auto& t : seen) n += t.waits_s.size();
        return n;
    };
    w.on_synced_commit([&](const catalog::CommitTiming& t) {
        std::lock_guard lk(mu);
        seen.push_back(t);
    });
    w.run([](catalog::Db& db) { db.exec("CREATE TABLE t(x INTEGER)"); });
    std::promise<void> posted;
    w.post([](catalog::Db& db) { db.exec("INSERT INTO t VALUES (0)"); });
    w.post([&](catalog::Db&) { posted.set_value(); });
    posted.get_future().get();
    std::vector<std::thread> callers;
    for (int i = 1; i <= 8; ++i) {
        callers.emplace_back([&w, i] {
            w.run(
                [i](catalog::Db& db) { db.prepare("INSERT INTO t VALUES (?)").bind(1, i).run(); });
        });
    }
    for (auto& c : callers) c.join();
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (waits_seen() < 9 && std::chrono::steady_clock::now() < deadline)
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    w.on_synced_commit({});
    w.run([](catalog::Db& db) { db.exec("INSERT INTO t VALUES (9)"); });
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    EXPECT_EQ(waits_seen(), 9u) << "one wait per caller, none for the posts or after the clear";
    std::lock_guard lk(mu);
    for (const auto& t : seen) {
        EXPECT_GT(t.commit_s, 0.0);
        EXPECT_GT(t.work_s, 0.0);
        for (double wait : t.waits_s) EXPECT_GE(wait, t.work_s + t.commit_s);
    }
}

TEST(Writer, ConcurrentCallersAndPostsEachGetTheirOwnOutcome) {
    TempDir d;
    const auto file = d.path() / "c.sqlite";
    constexpr int kThreads = 8, kPerThread = 150, kPosts = 400;
    int expected_thrown = 0;  // tasks with v % 7 == 0 throw
    for (int t = 0; t < kThreads; ++t)
        for (int i = 0; i < kPerThread; ++i) expected_thrown += (t * 1000 + i) % 7 == 0;
    {
        catalog::Writer w(file, {});
        w.run([](catalog::Db& db) { db.exec("CREATE TABLE t(x INTEGER, posted INTEGER)"); });
        std::atomic<int> wrong{0}, thrown{0};
        std::vector<std::thread> threads;
        for (int t = 0; t < kThreads; ++t) {
            threads.emplace_back([&, t] {
                for (int i = 0; i < kPerThread; ++i) {
                    const int v = t * 1000 + i;
                    try {
                        int got = w.run([v](catalog::Db& db) {
                            db.prepare("INSERT INTO t VALUES (?, 0)").bind(1, v).run();
                            // Thrown after the insert: its savepoint must undo it alone.
                            if (v % 7 == 0) throw std::runtime_error("task " + std::to_string(v));
                            return v;
                        });
                        if (got != v) ++wrong;
                    } catch (const std::runtime_error& e) {
                        if (v % 7 != 0 || e.what() != "task " + std::to_string(v)) ++wrong;
                        ++thrown;
                    }
                }
            });
        }
        threads.emplace_back([&] {
            for (int i = 0; i < kPosts; ++i) {
                w.post([i](catalog::Db& db) {
                    db.prepare("INSERT INTO t VALUES (?, 1)").bind(1, i).run();
                });
            }
        });
        for (auto& th : threads) th.join();
        EXPECT_EQ(wrong.load(), 0) << "a caller got another task's result or error";
        EXPECT_EQ(thrown.load(), expected_thrown);
        EXPECT_LT(w.transactions(), static_cast<std::uint64_t>(kThreads * kPerThread + kPosts));
    }  // the destructor commits posts still queued
    catalog::Db db(file, catalog::Db::Mode::read_only, 1000);
    auto s =
        db.prepare("SELECT sum(posted = 0), sum(posted = 1), sum(posted = 0 AND x % 7 = 0) FROM t");
    ASSERT_TRUE(s.step());
    EXPECT_EQ(s.i64(0), kThreads * kPerThread - expected_thrown);
    EXPECT_EQ(s.i64(1), kPosts);
    EXPECT_EQ(s.i64(2), 0) << "a failed task's insert survived its savepoint";
}

TEST(Catalog, ListFiltersAndKeysetOrder) {
    TempDir d;
    catalog::Catalog c(d.path() / "c.sqlite", {});
    std::vector<std::string> ids;
    for (int i = 0; i < 6; ++i) {
        auto r = one_job("alice", i);
        // The catalog keeps what it is given: the listing columns are set directly.
        r.jobs[0].canonical_spec = tiny_spec(i, i % 2 ? "IV" : "III", 4 + i);
        r.jobs[0].index.series = i % 2 ? "IV" : "III";
        r.jobs[0].index.n = 4 + i;
        r.jobs[0].index.seed = i;
        if (i % 3 == 0) r.jobs[0].index.label = "every third";
        ids.push_back(c.submit(r).job_ids[0]);
    }
    catalog::JobFilter f;
    f.series = "IV";
    EXPECT_EQ(c.list_jobs(f).size(), 3u);
    f = {};
    f.label = "every third";
    auto labelled = c.list_jobs(f);
    ASSERT_EQ(labelled.size(), 2u);
    EXPECT_EQ(labelled[0].index.label, "every third");
    f = {};
    f.n = 6;
    auto one = c.list_jobs(f);
    ASSERT_EQ(one.size(), 1u);
    EXPECT_EQ(one[0].id, ids[2]);
    f = {};
    f.ascending = true;
    f.limit = 2;
    auto p1 = c.list_jobs(f);
    ASSERT_EQ(p1.size(), 2u);
    f.after = std::make_pair(p1[1].created_at, p1[1].id);
    auto p2 = c.list_jobs(f);
    ASSERT_EQ(p2.size(), 2u);
    EXPECT_EQ(p1[0].id, ids[0]);
    EXPECT_EQ(p2[0].id, ids[2]);
}
