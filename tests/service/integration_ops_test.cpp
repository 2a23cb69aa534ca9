// Operations against the real demlabd: backup during a running campaign and restore into a
// fresh data directory; tampered backups refused; a schema-1 catalog migrated and served;
// pins (owner only) and the retention policy; structured logs.
#include <gtest/gtest.h>

#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "catalog/migrations.hpp"
#include "common/sha256.hpp"
#include "harness.hpp"
#include "test_util.hpp"

using namespace demlab::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> fake(int steps, int step_ms, int workers = 2) {
    return {"--runner",
            "fake",
            "--fake-steps",
            std::to_string(steps),
            "--fake-step-ms",
            std::to_string(step_ms),
            "--workers",
            std::to_string(workers),
            "--progress-interval-ms",
            "20"};
}

std::string demlabd() { return DEMLABD_PATH; }

std::set<std::string> ids_in_state(std::uint16_t port, const std::string& state,
                                   const std::string& token = {}) {
    std::map<std::string, std::string> h;
    if (!token.empty()) h["Authorization"] = "Bearer " + token;
    auto r = http(port, "GET", "/v1/jobs?limit=1000&state=" + state, "", h);
    std::set<std::string> out;
    json body = r.json();  // (not r.json()["items"] in the for: that temporary would dangle)
    for (const auto& j : body["items"]) out.insert(j["id"].get<std::string>());
    return out;
}

std::string payload_sha(std::uint16_t port, const std::string& id, int* status = nullptr,
                        const std::string& token = {}) {
    std::map<std::string, std::string> h;
    if (!token.empty()) h["Authorization"] = "Bearer " + token;
    auto p = http(port, "GET", "/v1/results/" + id + "/payload", "", h);
    if (status) *status = p.status;
    return p.status == 200 ? demlab::server::sha256_hex(p.body) : "";
}

std::string catalog_sha(std::uint16_t port, const std::string& id) {
    return http(port, "GET", "/v1/results/" + id).json()["payload"].value("sha256", "");
}

/// Single-quoted for /bin/sh (temp paths hold no quotes).
std::string q(const fs::path& p) {
    std::string s = p.string();
    s.insert(0, 1, '\'');
    s.push_back('\'');
    return s;
}

}  // namespace

TEST(ServiceOps, BackupDuringRunningCampaignRestoresEveryFinishedResult) {
    TempDir d;
    fs::path data = d.path() / "data", bdir = d.path() / "backup", fresh = d.path() / "fresh";
    Daemon dm(data, fake(8, 40, 2));
    ASSERT_TRUE(dm.start()) << dm.log();
    auto r = http(dm.port(), "POST", "/v1/jobs",
                  tiny_campaign("backup", {2, 3, 4, 5, 6, 7, 8, 9}, 5).dump());
    ASSERT_EQ(r.status, 202) << r.body;
    // Wait until some results are finished while others still run or wait.
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (ids_in_state(dm.port(), "succeeded").size() < 3 &&
           std::chrono::steady_clock::now() < deadline) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    auto before = ids_in_state(dm.port(), "succeeded");
    ASSERT_GE(before.size(), 3u);
    auto [rc, out] = run_command(demlabd() + " backup --data " + q(data) + " " + q(bdir) + " 2>&1");
    auto after = ids_in_state(dm.port(), "succeeded");
    ASSERT_EQ(rc, 0) << out;
    EXPECT_LT(after.size(), 8u) << "the campaign finished before the backup; nothing ran during it";
    EXPECT_FALSE(ids_in_state(dm.port(), "running").empty() && after.size() == 8u);
    std::map<std::string, std::string> sha;
    for (const auto& id : after) sha[id] = catalog_sha(dm.port(), id);
    auto manifest = json::parse(std::ifstream(bdir / "manifest.json"), nullptr, false);
    ASSERT_TRUE(manifest.is_object());
    std::set<std::string> in_backup;
    for (const auto& f : manifest["files"]) {
        if (f.contains("job_id")) in_backup.insert(f["job_id"].get<std::string>());
    }
    for (const auto& id : before) EXPECT_TRUE(in_backup.count(id)) << id << " missing";
    for (const auto& id : in_backup) EXPECT_TRUE(after.count(id)) << id << " not finished";
    EXPECT_EQ(dm.terminate(), 0);

    auto [rrc, rout] =
        run_command(demlabd() + " restore --data " + q(fresh) + " " + q(bdir) + " 2>&1");
    ASSERT_EQ(rrc, 0) << rout;
    Daemon re(fresh, fake(8, 10, 2));
    ASSERT_TRUE(re.start()) << re.log();
    auto restored = ids_in_state(re.port(), "succeeded");
    for (const auto& id : in_backup) {
        ASSERT_TRUE(restored.count(id)) << id;
        EXPECT_EQ(catalog_sha(re.port(), id), sha[id]);
        EXPECT_EQ(payload_sha(re.port(), id), sha[id]) << id;
    }
    // Jobs that were queued or running at backup time run again in the restored daemon.
    std::string campaign = r.json()["id"];
    deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    json c;
    while (std::chrono::steady_clock::now() < deadline) {
        c = http(re.port(), "GET", "/v1/campaigns/" + campaign).json();
        if (c.value("done", false)) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_EQ(c["states"].value("succeeded", 0), 8) << c.dump();
    // A second restore over the (now non-empty) data directory is refused.
    auto [rc3, out3] =
        run_command(demlabd() + " restore --data " + q(fresh) + " " + q(bdir) + " 2>&1");
    EXPECT_EQ(rc3, 1);
    EXPECT_NE(out3.find("not empty"), std::string::npos) << out3;
    EXPECT_EQ(re.terminate(), 0);
}

TEST(ServiceOps, TamperedBackupIsRefusedNamingTheFile) {
    TempDir d;
    fs::path data = d.path() / "data", bdir = d.path() / "backup", fresh = d.path() / "fresh";
    Daemon dm(data, fake(2, 5, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(3).dump());
    std::string id = r.json()["id"];
    ASSERT_EQ(wait_state(dm.port(), id, {"succeeded"}, 10000), "succeeded");
    auto [rc, out] = run_command(demlabd() + " backup --data " + q(data) + " " + q(bdir) + " 2>&1");
    ASSERT_EQ(rc, 0) << out;
    auto [vrc, vout] = run_command(demlabd() + " verify-backup " + q(bdir) + " 2>&1");
    EXPECT_EQ(vrc, 0) << vout;
    {
        std::fstream f(bdir / "payloads" / (id + ".h5"), std::ios::in | std::ios::out);
        f.seekp(3);
        f.put('#');
    }
    auto [rrc, rout] =
        run_command(demlabd() + " restore --data " + q(fresh) + " " + q(bdir) + " 2>&1");
    EXPECT_EQ(rrc, 1);
    EXPECT_NE(rout.find("refused"), std::string::npos) << rout;
    EXPECT_NE(rout.find("payloads/" + id + ".h5"), std::string::npos) << rout;
    EXPECT_FALSE(fs::exists(fresh));
    auto [nrc, nout] = run_command(demlabd() + " restore " + q(bdir) + " 2>&1");
    EXPECT_EQ(nrc, 2);
    EXPECT_NE(nout.find("--data"), std::string::npos) << nout;
    EXPECT_EQ(dm.terminate(), 0);
}

TEST(ServiceOps, MigratesCatalogOfSchemaV1AndServesItsJobs) {
    TempDir d;
    fs::path fixture = fs::path(DEMLAB_SOURCE_DIR) / "tests/service/data/catalog-v1";
    fs::path data = d.path() / "data";
    fs::create_directories(data);
    fs::copy(fixture, data, fs::copy_options::recursive);
    Daemon dm(data, fake(2, 5, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    auto all = http(dm.port(), "GET", "/v1/jobs?limit=100").json();
    ASSERT_EQ(all["count"], 6) << all.dump();
    auto ok = ids_in_state(dm.port(), "succeeded");
    EXPECT_EQ(ok.size(), 4u);
    for (const auto& id : ok) {
        std::string s = catalog_sha(dm.port(), id);
        EXPECT_EQ(s.size(), 64u);
        EXPECT_EQ(payload_sha(dm.port(), id), s) << id;
    }
    auto failed = http(dm.port(), "GET", "/v1/jobs/j01a27b231e5a00014d51").json();
    EXPECT_EQ(failed["state"], "failed");
    EXPECT_EQ(failed["error"]["code"], "demlab.limits.007");
    EXPECT_EQ(failed["pinned"], false);
    auto camp = http(dm.port(), "GET", "/v1/campaigns/c01a27b22e3e20003f0f8").json();
    EXPECT_EQ(camp["done"], true);
    auto pin = http(dm.port(), "POST", "/v1/jobs/j01a27b22dd1e00018d71/pin");
    EXPECT_EQ(pin.status, 200) << pin.body;
    EXPECT_EQ(pin.json()["pinned"], true);
    // The migrated catalog still takes new work.
    auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(99).dump());
    ASSERT_EQ(r.status, 202);
    EXPECT_EQ(wait_state(dm.port(), r.json()["id"], {"succeeded"}, 10000), "succeeded");
    EXPECT_EQ(dm.terminate(), 0);
    auto [rc, out] = run_command("sqlite3 " + q(data / "catalog.sqlite") +
                                 " 'SELECT version FROM schema_version' 2>/dev/null");
    if (rc == 0) {
        EXPECT_EQ(out, std::to_string(demlab::server::catalog::migrations().size()) + "\n");
    }
}

TEST(ServiceOps, ExampleConfigParsesAndBadSettingsExit2) {
    // docker/demlabd.example.toml is what operations.md installs: each of its keys is an option.
    TempDir d;
    const std::string data = " --data " + q(d.path());
    const fs::path example = fs::path(DEMLAB_SOURCE_DIR) / "docker/demlabd.example.toml";
    auto [rc, out] = run_command(demlabd() + " --config " + q(example) + data + " user list 2>&1");
    EXPECT_EQ(rc, 0) << out;
    // A misspelt key, a bad value (in the file or on the command line), an unknown option: exit 2,
    // which demlabd.service's RestartPreventExitStatus does not restart.
    std::ofstream(d.path() / "typo.toml") << "vizibility = \"own\"\n";
    std::ofstream(d.path() / "value.toml") << "visibility = \"nobody\"\n";
    for (const std::string& args :
         {"--config " + q(d.path() / "typo.toml"), "--config " + q(d.path() / "value.toml"),
          std::string("--workers 0"), std::string("--bogus")}) {
        auto [brc, bout] = run_command(demlabd() + " " + args + data + " user list 2>&1");
        EXPECT_EQ(brc, 2) << args << ": " << bout;
    }
    auto [trc, tout] =
        run_command(demlabd() + " --config " + q(d.path() / "typo.toml") + data + " 2>&1");
    EXPECT_EQ(trc, 2);
    EXPECT_NE(tout.find("vizibility"), std::string::npos) << tout;
    EXPECT_EQ(run_command(demlabd() + " --help").first, 0);
}

TEST(ServiceOps, PinIsOwnerOnlyAndRetentionSparesPinnedJobs) {
    TempDir d;
    fs::path data = d.path() / "data";
    fs::create_directories(data);
    auto token = [&](const std::string& name) {
        auto [rc, out] =
            run_command(demlabd() + " user add " + name + " --data " + q(data) + " 2>/dev/null");
        EXPECT_EQ(rc, 0);
        return out.substr(0, out.find('\n'));
    };
    std::string alice = token("alice"), bob = token("bob");
    auto args = fake(6, 40, 2);
    for (const char* a : {"--retention-failed-days", "0", "--retention-succeeded-days", "0",
                          "--retention-interval-s", "0.1"}) {
        args.push_back(a);
    }
    Daemon dm(data, args);
    ASSERT_TRUE(dm.start()) << dm.log();
    std::map<std::string, std::string> ha = {{"Authorization", "Bearer " + alice}};
    std::map<std::string, std::string> hb = {{"Authorization", "Bearer " + bob}};
    auto sub = [&](int seed) {
        auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(seed).dump(), ha);
        EXPECT_EQ(r.status, 202) << r.body;
        return r.json().value("id", "");
    };
    std::string keep = sub(1), lose = sub(2);
    auto p = http(dm.port(), "POST", "/v1/jobs/" + keep + "/pin", "", ha);
    ASSERT_EQ(p.status, 200) << p.body;
    EXPECT_EQ(p.json()["pinned_by"], "alice");
    EXPECT_EQ(http(dm.port(), "POST", "/v1/jobs/" + lose + "/pin", "", hb).json()["code"],
              "demlab.auth.003");
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + keep + "/pin", "", hb).status, 403);
    EXPECT_EQ(http(dm.port(), "POST", "/v1/jobs/nope/pin", "", ha).status, 404);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs/" + keep + "/pin", "", ha).status, 405);
    EXPECT_EQ(http(dm.port(), "POST", "/v1/jobs/" + keep + "/pin", "").status, 401);
    ASSERT_EQ(wait_state(dm.port(), keep, {"succeeded"}, 10000, alice), "succeeded");
    ASSERT_EQ(wait_state(dm.port(), lose, {"succeeded"}, 10000, alice), "succeeded");
    // A running job cancelled leaves a checkpoint, which retention deletes too.
    std::string cancelled = sub(3);
    ASSERT_EQ(wait_state(dm.port(), cancelled, {"running"}, 10000, alice), "running");
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    http(dm.port(), "DELETE", "/v1/jobs/" + cancelled, "", ha);
    ASSERT_EQ(wait_state(dm.port(), cancelled, {"cancelled"}, 10000, alice), "cancelled");
    // Give the 0.1 s sweep time to run.
    auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    int st = 0;
    while (std::chrono::steady_clock::now() < deadline) {
        payload_sha(dm.port(), lose, &st, alice);
        auto cj = http(dm.port(), "GET", "/v1/jobs/" + cancelled, "", ha).json();
        if (st == 410 && !cj["purged_at"].is_null()) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_EQ(st, 410);
    EXPECT_FALSE(fs::exists(data / "payloads" / (lose + ".h5")));
    EXPECT_FALSE(fs::exists(data / "checkpoints" / (cancelled + ".ckpt")));
    EXPECT_EQ(http(dm.port(), "GET", "/v1/results/" + lose + "/payload", "", ha).json()["code"],
              "demlab.resource.003");
    EXPECT_EQ(http(dm.port(), "GET", "/v1/results/" + lose, "", ha).status, 200);  // summary
    // catalog_sha() sends no token: read it with alice's.
    auto kr = http(dm.port(), "GET", "/v1/results/" + keep, "", ha).json();
    EXPECT_EQ(payload_sha(dm.port(), keep, &st, alice), kr["payload"]["sha256"]);
    EXPECT_EQ(st, 200);
    EXPECT_EQ(http(dm.port(), "POST", "/v1/jobs/" + lose + "/pin", "", ha).status, 409);
    // Unpinned, the kept job goes at the next sweep.
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + keep + "/pin", "", ha).json()["pinned"],
              false);
    deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
    while (std::chrono::steady_clock::now() < deadline) {
        payload_sha(dm.port(), keep, &st, alice);
        if (st == 410) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    EXPECT_EQ(st, 410);
    auto metrics = http(dm.port(), "GET", "/v1/metrics").body;
    EXPECT_NE(metrics.find("demlab_retention_purged_jobs_total 3"), std::string::npos) << metrics;
    EXPECT_EQ(dm.terminate(), 0);
}

TEST(ServiceOps, StructuredLogsAreOneJsonObjectPerLineWithJobIdAndCode) {
    TempDir d;
    auto args = fake(10, 100, 1);
    args.insert(args.end(), {"--max-wall-time-s", "0.3", "--log-format", "json"});
    Daemon dm(d.path() / "data", args);
    ASSERT_TRUE(dm.start()) << dm.log();
    auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(4).dump());
    std::string id = r.json()["id"];
    ASSERT_EQ(wait_state(dm.port(), id, {"failed"}, 10000), "failed");
    EXPECT_EQ(dm.terminate(), 0);
    std::istringstream lines(dm.log());
    std::string line;
    bool failed_line = false, started = false;
    int n = 0;
    while (std::getline(lines, line)) {
        if (line.rfind("demlabd listening on", 0) == 0) continue;  // stdout, for scripts
        auto j = json::parse(line, nullptr, false);
        ASSERT_TRUE(j.is_object()) << line;
        ++n;
        for (const char* k : {"ts", "level", "event", "job_id", "code", "msg"}) {
            EXPECT_TRUE(j.contains(k)) << k << " missing in " << line;
        }
        if (j["event"] == "job.failed" && j["job_id"] == id) {
            failed_line = true;
            EXPECT_EQ(j["code"], "demlab.limits.007");
            EXPECT_EQ(j["level"], "warn");
        }
        if (j["event"] == "daemon.started") started = true;
    }
    EXPECT_GE(n, 3);
    EXPECT_TRUE(failed_line) << dm.log();
    EXPECT_TRUE(started);

    // --log-level warn drops info events; --log-format text is not JSON.
    TempDir d2;
    Daemon quiet(d2.path() / "data",
                 {"--runner", "fake", "--log-level", "warn", "--log-format", "text"});
    ASSERT_TRUE(quiet.start()) << quiet.log();
    EXPECT_EQ(quiet.terminate(), 0);
    EXPECT_EQ(quiet.log().find("daemon.started"), std::string::npos) << quiet.log();
    auto [rc, out] =
        run_command(demlabd() + " --log-level loud --data " + q(d2.path() / "x") + " 2>&1");
    EXPECT_NE(rc, 0);
    EXPECT_NE(out.find("--log-level"), std::string::npos) << out;
    EXPECT_NE(out.find("debug"), std::string::npos) << out;
    auto [rc2, out2] = run_command(demlabd() + " --retention-failed-days soon --data " +
                                   q(d2.path() / "x") + " 2>&1");
    EXPECT_EQ(rc2, 2);
    EXPECT_NE(out2.find("--retention-failed-days"), std::string::npos) << out2;
}
