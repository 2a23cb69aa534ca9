// Operations pieces without a daemon: the server's problem codes come from the one catalogue,
// structured log lines, retention (injected "now", aged rows, pins), migration of a checked-in
// schema-1 catalog, backup/restore verification and refusals.
#include <gtest/gtest.h>

#include <cctype>
#include <fstream>
#include <map>
#include <sstream>

#include "api/job_json.hpp"
#include "catalog/catalog.hpp"
#include "catalog/db.hpp"
#include "catalog/migrations.hpp"
#include "common/log.hpp"
#include "common/sha256.hpp"
#include "common/util.hpp"
#include "jobs/index_fields.hpp"
#include "ops/backup.hpp"
#include "ops/retention.hpp"
#include "spec/canonical.hpp"
#include "test_util.hpp"

using namespace demlab::server;
using demlab::test::TempDir;
using demlab::test::tiny_spec;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

const fs::path k_src = DEMLAB_SOURCE_DIR;
const fs::path k_fixture = k_src / "tests" / "service" / "data" / "catalog-v1";

std::string read(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

void write(const fs::path& p, const std::string& s) {
    fs::create_directories(p.parent_path());
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out << s;
}

std::string submit(catalog::Catalog& c, const std::string& owner, int seed) {
    catalog::SubmitRequest r;
    r.owner = owner;
    catalog::NewJob j;
    j.canonical_spec = tiny_spec(seed);
    j.spec_hash = sha256_hex(j.canonical_spec.dump());
    j.index = jobs::index_fields(demlab::spec::canonicalize_experiment(j.canonical_spec));
    r.jobs.push_back(j);
    r.body_sha256 = j.spec_hash;
    r.make_response = [](const std::vector<std::string>& ids, const std::optional<std::string>&,
                         const std::optional<std::string>& existing) {
        return catalog::StoredResponse{200, existing ? *existing : ids.at(0), ""};
    };
    auto out = c.submit(r);
    return out.job_ids.at(0);
}

/// Puts a job into a terminal state that ended `age_ms` before `now` (and gives succeeded jobs
/// a result row and a payload file; failed/cancelled ones a checkpoint).
void age_job(catalog::Catalog& c, const fs::path& data, const std::string& id,
             const std::string& state, std::int64_t now, std::int64_t age_ms) {
    c.writer().run([&](catalog::Db& db) {
        db.prepare("UPDATE jobs SET state=?, finished_at=? WHERE id=?")
            .bind(1, state)
            .bind(2, now - age_ms)
            .bind(3, id)
            .run();
        if (state == "succeeded") {
            std::string body = "payload of " + id;
            write(data / "payloads" / (id + ".h5"), body);
            db.prepare(
                  "INSERT INTO results(job_id, summary, payload_path, payload_size, "
                  "payload_sha256, created_at) VALUES (?, '{}', ?, ?, ?, ?)")
                .bind(1, id)
                .bind(2, "payloads/" + id + ".h5")
                .bind(3, static_cast<std::int64_t>(body.size()))
                .bind(4, sha256_hex(body))
                .bind(5, now - age_ms)
                .run();
        } else {
            write(data / "checkpoints" / (id + ".ckpt"), "ckpt");
        }
    });
}

constexpr std::int64_t k_day = 86400000;

}  // namespace

// One catalogue of problem codes (spec::codes, checked against proto/problems.md by
// tests/unit/spec): the daemon raises codes only through it, never as a string literal that could
// drift from the contract.
TEST(OpsCodes, TheServerWritesNoCodeOutsideTheCatalogue) {
    // A code literal: "demlab." + lower-case group + "." + three digits + closing quote. Matched
    // by hand: GCC 12 warns falsely (-Wmaybe-uninitialized) inside std::regex at -O2.
    auto first_code_literal = [](const std::string& text) -> std::string {
        for (auto at = text.find("\"demlab."); at != std::string::npos;
             at = text.find("\"demlab.", at + 1)) {
            std::size_t i = at + 8, group = i;
            while (i < text.size() && std::islower(static_cast<unsigned char>(text[i]))) ++i;
            if (i == group || i + 5 > text.size() || text[i] != '.') continue;
            const bool digits = std::isdigit(static_cast<unsigned char>(text[i + 1])) &&
                                std::isdigit(static_cast<unsigned char>(text[i + 2])) &&
                                std::isdigit(static_cast<unsigned char>(text[i + 3]));
            if (digits && text[i + 4] == '"') return text.substr(at, i + 5 - at);
        }
        return {};
    };
    EXPECT_EQ(first_code_literal("x = \"demlab.system.001\";"), "\"demlab.system.001\"");
    EXPECT_EQ(first_code_literal("see demlab.system.001 and \"demlab.\""), "");
    int files = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(k_src / "server")) {
        const auto ext = e.path().extension();
        if (ext != ".cpp" && ext != ".hpp") continue;
        ++files;
        const std::string found = first_code_literal(read(e.path()));
        EXPECT_EQ(found, "") << e.path() << " writes " << found << " as a literal: use spec::codes";
    }
    EXPECT_GT(files, 40);
}

TEST(OpsLog, JsonLinesCarryTheFixedFieldsAndExtras) {
    auto line = log::format_line(log::Format::json, 0, log::Level::warn, "job.failed", "j1",
                                 "demlab.limits.007", "too \"slow\"\n", {{"attempt", 2}});
    auto j = json::parse(line);
    EXPECT_EQ(j["ts"], "1970-01-01T00:00:00.000Z");
    EXPECT_EQ(j["level"], "warn");
    EXPECT_EQ(j["event"], "job.failed");
    EXPECT_EQ(j["job_id"], "j1");
    EXPECT_EQ(j["code"], "demlab.limits.007");
    EXPECT_EQ(j["msg"], "too \"slow\"\n");
    EXPECT_EQ(j["attempt"], 2);
    EXPECT_EQ(line.find('\n'), std::string::npos);  // one line per event
    EXPECT_EQ(line.rfind("{\"ts\":", 0), 0u);
    auto k = json::parse(log::format_line(log::Format::json, 0, log::Level::info, "daemon.started",
                                          "", "", "x", {{"msg", "must not override"}}));
    EXPECT_TRUE(k["job_id"].is_null());
    EXPECT_TRUE(k["code"].is_null());
    EXPECT_EQ(k["msg"], "x");
    auto t = log::format_line(log::Format::text, 0, log::Level::error, "job.failed", "j1",
                              "demlab.system.002", "boom", nullptr);
    EXPECT_EQ(t, "1970-01-01T00:00:00.000Z error job.failed job=j1 code=demlab.system.002: boom");
    EXPECT_EQ(log::parse_level("warn"), log::Level::warn);
    EXPECT_FALSE(log::parse_level("verbose"));
    EXPECT_FALSE(log::parse_format("xml"));
}

TEST(OpsRetention, DaysFlagParsesKeepAndNumbersAndNamesTheFlagOnError) {
    EXPECT_FALSE(ops::parse_retention_days("--retention-failed-days", "keep"));
    EXPECT_EQ(ops::parse_retention_days("--x", "30"), 30 * k_day);
    EXPECT_EQ(ops::parse_retention_days("--x", "0.5"), k_day / 2);
    EXPECT_EQ(ops::parse_retention_days("--x", "0"), 0);
    for (const char* bad : {"-1", "abc", "", "3d", "1e9"}) {
        try {
            ops::parse_retention_days("--retention-failed-days", bad);
            ADD_FAILURE() << bad << " accepted";
        } catch (const std::invalid_argument& e) {
            std::string m = e.what();
            EXPECT_NE(m.find("--retention-failed-days"), std::string::npos) << m;
            EXPECT_NE(m.find("keep"), std::string::npos) << m;
        }
    }
}

TEST(OpsRetention, SweepDeletesOnlyExpiredUnpinnedFilesAtTheInjectedNow) {
    TempDir d;
    catalog::Catalog c(d.path() / "catalog.sqlite", {});
    const std::int64_t now = 1'900'000'000'000;  // an injected "now", far from the real clock
    std::string old_failed = submit(c, "alice", 1), new_failed = submit(c, "alice", 2);
    std::string old_cancelled = submit(c, "alice", 3), pinned_failed = submit(c, "alice", 4);
    std::string old_ok = submit(c, "alice", 5), pinned_ok = submit(c, "alice", 6);
    std::string queued = submit(c, "alice", 7);
    age_job(c, d.path(), old_failed, "failed", now, 10 * k_day);
    age_job(c, d.path(), new_failed, "failed", now, 6 * k_day);
    age_job(c, d.path(), old_cancelled, "cancelled", now, 8 * k_day);
    age_job(c, d.path(), pinned_failed, "failed", now, 100 * k_day);
    age_job(c, d.path(), old_ok, "succeeded", now, 100 * k_day);
    age_job(c, d.path(), pinned_ok, "succeeded", now, 100 * k_day);
    EXPECT_EQ(c.set_pin(pinned_failed, "bob", true), catalog::PinOutcome::forbidden);
    EXPECT_EQ(c.set_pin(pinned_failed, "alice", true), catalog::PinOutcome::changed);
    EXPECT_EQ(c.set_pin(pinned_failed, "alice", true), catalog::PinOutcome::unchanged);
    EXPECT_EQ(c.set_pin(pinned_ok, "alice", true), catalog::PinOutcome::changed);
    EXPECT_EQ(c.set_pin("nope", "alice", true), catalog::PinOutcome::not_found);

    auto ckpt = [&](const std::string& id) {
        return fs::exists(d.path() / "checkpoints" / (id + ".ckpt"));
    };
    auto payload = [&](const std::string& id) {
        return fs::exists(d.path() / "payloads" / (id + ".h5"));
    };
    // Default policy keeps everything.
    EXPECT_EQ(ops::sweep(c, d.path(), {}, now).jobs, 0);
    // Failed/cancelled after 7 days; succeeded kept.
    catalog::RetentionPolicy p;
    p.failed_ms = 7 * k_day;
    auto rep = ops::sweep(c, d.path(), p, now);
    EXPECT_EQ(rep.jobs, 2);
    EXPECT_EQ(rep.files, 2);
    EXPECT_FALSE(ckpt(old_failed));
    EXPECT_FALSE(ckpt(old_cancelled));
    EXPECT_TRUE(ckpt(new_failed));     // younger than 7 days
    EXPECT_TRUE(ckpt(pinned_failed));  // pinned
    EXPECT_TRUE(payload(old_ok));
    EXPECT_TRUE(c.get_job(old_failed)->purged_at);
    EXPECT_FALSE(c.get_job(new_failed)->purged_at);
    // A day later the 6-day-old one is due; a second sweep at the same time does nothing.
    EXPECT_EQ(ops::sweep(c, d.path(), p, now + k_day).jobs, 1);
    EXPECT_FALSE(ckpt(new_failed));
    EXPECT_EQ(ops::sweep(c, d.path(), p, now + k_day).jobs, 0);
    // Succeeded after 30 days: the payload goes, the summary stays, pins still protect.
    p.succeeded_ms = 30 * k_day;
    EXPECT_EQ(ops::sweep(c, d.path(), p, now + k_day).jobs, 1);
    EXPECT_FALSE(payload(old_ok));
    EXPECT_TRUE(payload(pinned_ok));
    EXPECT_TRUE(c.get_result(old_ok));
    EXPECT_EQ(c.get_job(queued)->state, "queued");
    auto jj = api::job_to_json(*c.get_job(pinned_ok));
    EXPECT_EQ(jj["pinned"], true);
    EXPECT_EQ(jj["pinned_by"], "alice");
    EXPECT_FALSE(api::job_to_json(*c.get_job(old_ok))["purged_at"].is_null());
    // A purged job cannot be pinned; unpinning exposes a job to the next sweep.
    EXPECT_EQ(c.set_pin(old_ok, "alice", true), catalog::PinOutcome::purged);
    EXPECT_EQ(c.set_pin(pinned_ok, "alice", false), catalog::PinOutcome::changed);
    EXPECT_EQ(ops::sweep(c, d.path(), p, now + k_day).jobs, 1);
    EXPECT_FALSE(payload(pinned_ok));
    // The same spec as a purged success runs again instead of returning a payload-less result.
    EXPECT_NE(submit(c, "alice", 5), old_ok);
}

TEST(OpsMigrations, CheckedInSchema1CatalogOpensAndMigrates) {
    TempDir d;
    fs::copy_file(k_fixture / "catalog.sqlite", d.path() / "catalog.sqlite");
    {
        catalog::Db db(d.path() / "catalog.sqlite", catalog::Db::Mode::read_only, 1000);
        EXPECT_EQ(catalog::schema_version(db), 1);
    }
    catalog::Catalog c(d.path() / "catalog.sqlite", {});
    {
        catalog::Db db(d.path() / "catalog.sqlite", catalog::Db::Mode::read_only, 1000);
        EXPECT_EQ(catalog::schema_version(db), static_cast<int>(catalog::migrations().size()));
    }
    catalog::JobFilter f;
    f.limit = 100;
    auto jobs = c.list_jobs(f);
    ASSERT_EQ(jobs.size(), 6u);
    std::map<std::string, int> states;
    for (const auto& j : jobs) {
        ++states[j.state];
        EXPECT_FALSE(j.pinned_at);
        EXPECT_FALSE(j.purged_at);
    }
    EXPECT_EQ(states["succeeded"], 4);
    EXPECT_EQ(states["failed"], 1);
    EXPECT_EQ(states["cancelled"], 1);
    auto r = c.get_result("j01a27b22dd1e00018d71");
    ASSERT_TRUE(r);
    EXPECT_EQ(r->payload_sha256, sha256_file_hex(k_fixture / r->payload_path));
    EXPECT_EQ(c.set_pin("j01a27b22dd1e00018d71", "local", true), catalog::PinOutcome::changed);
}

class OpsBackup : public ::testing::Test {
  protected:
    void SetUp() override {
        data_ = d_.path() / "data";
        fs::create_directories(data_);
        catalog::Catalog c(data_ / "catalog.sqlite", {});
        for (int i = 0; i < 3; ++i) {
            ids_.push_back(submit(c, "alice", 10 + i));
            age_job(c, data_, ids_.back(), "succeeded", now_ms(), 0);
        }
        submit(c, "alice", 20);  // still queued
    }
    TempDir d_;
    fs::path data_;
    std::vector<std::string> ids_;
};

TEST_F(OpsBackup, CopiesCatalogAndPayloadsWithAManifestThatRestores) {
    fs::path b = d_.path() / "backup";
    auto rep = ops::backup(data_, b, "test");
    EXPECT_EQ(rep.payloads, 3);
    EXPECT_TRUE(rep.problems.empty());
    auto m = json::parse(read(b / "manifest.json"));
    EXPECT_EQ(m["format"], "demlab-backup");
    ASSERT_EQ(m["files"].size(), 4u);
    EXPECT_EQ(m["files"][0]["path"], "catalog.sqlite");
    for (const auto& f : m["files"]) {
        EXPECT_EQ(f["sha256"], sha256_file_hex(b / f["path"].get<std::string>()));
    }
    EXPECT_FALSE(fs::exists(b / "catalog.sqlite-wal"));
    EXPECT_TRUE(ops::verify_backup(b).empty());
    // Into a backup directory that is not empty: refused.
    EXPECT_THROW(ops::backup(data_, b, "test"), ops::OpsError);
    fs::path n = d_.path() / "restored";
    auto rr = ops::restore(b, n);
    EXPECT_EQ(rr.payloads, 3);
    catalog::Catalog c(n / "catalog.sqlite", {});
    for (const auto& id : ids_) {
        auto r = c.get_result(id);
        ASSERT_TRUE(r);
        EXPECT_EQ(sha256_file_hex(n / r->payload_path), r->payload_sha256);
    }
    // A non-empty data directory is never overwritten.
    try {
        ops::restore(b, n);
        ADD_FAILURE() << "restore over a non-empty directory accepted";
    } catch (const ops::OpsError& e) {
        EXPECT_NE(std::string(e.what()).find("not empty"), std::string::npos) << e.what();
    }
}

TEST_F(OpsBackup, MismatchingPayloadIsLeftOutAndFlaggedInTheCopy) {
    write(data_ / "payloads" / (ids_[1] + ".h5"), "corrupted");
    fs::path b = d_.path() / "backup";
    auto rep = ops::backup(data_, b, "test");
    EXPECT_EQ(rep.payloads, 2);
    ASSERT_EQ(rep.problems.size(), 1u);
    EXPECT_NE(rep.problems[0].find(ids_[1]), std::string::npos);
    EXPECT_FALSE(fs::exists(b / "payloads" / (ids_[1] + ".h5")));
    EXPECT_TRUE(ops::verify_backup(b).empty());  // the copy is consistent: the job is flagged
    fs::path n = d_.path() / "restored";
    ops::restore(b, n);
    catalog::Catalog c(n / "catalog.sqlite", {});
    EXPECT_TRUE(c.get_job(ids_[1])->integrity_flag);
}

TEST_F(OpsBackup, RestoreRefusesABackupThatDoesNotVerifyNamingTheFile) {
    fs::path b = d_.path() / "backup";
    ops::backup(data_, b, "test");
    fs::path n = d_.path() / "restored";
    auto refused_naming = [&](const std::string& what) {
        try {
            ops::restore(b, n);
            ADD_FAILURE() << "restore accepted (" << what << ")";
        } catch (const ops::OpsError& e) {
            EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
        }
        EXPECT_FALSE(fs::exists(n));  // nothing written
    };
    std::string p1 = "payloads/" + ids_[0] + ".h5";
    std::string orig = read(b / p1);
    // 1. A payload changed in the backup.
    write(b / p1, orig + "x");
    refused_naming(p1);
    // 2. ... and the manifest edited to match: the catalog copy still disagrees.
    auto m = json::parse(read(b / "manifest.json"));
    for (auto& f : m["files"]) {
        if (f["path"] == p1) {
            f["sha256"] = sha256_file_hex(b / p1);
            f["size"] = fs::file_size(b / p1);
        }
    }
    write(b / "manifest.json", m.dump());
    refused_naming(p1);
    write(b / p1, orig);
    // 3. A file listed in the manifest is missing.
    m = json::parse(read(b / "manifest.json"));
    for (auto& f : m["files"]) {
        if (f["path"] == p1) f["sha256"] = sha256_hex(orig), f["size"] = orig.size();
    }
    write(b / "manifest.json", m.dump());
    EXPECT_TRUE(ops::verify_backup(b).empty());
    fs::rename(b / p1, b / "moved");
    refused_naming(p1);
    fs::rename(b / "moved", b / p1);
    // 4. A path escaping the backup; 5. no manifest at all.
    auto evil = m;
    evil["files"].push_back({{"path", "../data/catalog.sqlite"}, {"size", 1}, {"sha256", "x"}});
    write(b / "manifest.json", evil.dump());
    refused_naming("../data/catalog.sqlite");
    fs::remove(b / "manifest.json");
    refused_naming("manifest.json");
    write(b / "manifest.json", m.dump());
    EXPECT_NO_THROW(ops::restore(b, n));
}
