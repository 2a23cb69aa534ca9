// The real demlabd over loopback: submit -> progress -> result -> payload; campaigns; filters;
// cancel (queued, running, while the daemon is down); crash recovery; drain; SSE resume.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include "common/sha256.hpp"
#include "harness.hpp"
#include "test_util.hpp"

using namespace demlab::test;
using nlohmann::json;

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
            "20",
            "--sse-keepalive-ms",
            "300"};
}

// An assembly cache under `dir` holding the series examples' 400-disk packing of seed 1, pre-made
// in tests/protocol/data/assemblies (no compaction in the test).
[[maybe_unused]] std::filesystem::path premade_packing_cache(const std::filesystem::path& dir) {
    const std::filesystem::path packings = dir / "packings";
    std::filesystem::create_directories(packings);
    for (const char* ext : {".h5", ".json"}) {
        const std::string f =
            std::string("7c4a1b637300dc5924454d5b5cbc1cf1d06264be6c11f64266a93094eef396ca") + ext;
        std::filesystem::copy_file(
            std::filesystem::path(DEMLAB_SOURCE_DIR) / "tests/protocol/data/assemblies" / f,
            packings / f);
    }
    return packings;
}

std::string submit(std::uint16_t port, const json& spec, const std::string& query = "") {
    auto r = http(port, "POST", "/v1/jobs" + query, spec.dump());
    EXPECT_EQ(r.status, 202) << r.body;
    return r.json().value("id", "");
}

}  // namespace

TEST(ServiceCore, SubmitProgressResultPayloadVerifiedByHash) {
    TempDir d;
    Daemon dm(d.path(), fake(10, 30));
    ASSERT_TRUE(dm.start()) << dm.log();
    auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(1).dump());
    ASSERT_EQ(r.status, 202) << r.body;
    std::string id = r.json()["id"];
    EXPECT_EQ(r.header("location"), "/v1/jobs/" + id);
    // The event stream carries progress and ends after the terminal state.
    std::string events = read_events(dm.port(), "/v1/jobs/" + id + "/events", "", 20000);
    EXPECT_NE(events.find("event: progress"), std::string::npos) << events;
    EXPECT_NE(events.find("\"state\":\"running\""), std::string::npos);
    EXPECT_NE(events.find("\"state\":\"succeeded\""), std::string::npos) << events;
    auto job = http(dm.port(), "GET", "/v1/jobs/" + id).json();
    EXPECT_EQ(job["state"], "succeeded");
    EXPECT_DOUBLE_EQ(job["progress"].get<double>(), 1.0);
    // The job shows the spec it ran; the listing leaves it out.
    ASSERT_TRUE(job["spec"].is_object()) << job.dump();
    EXPECT_EQ(job["spec"]["series"], tiny_spec(1)["series"]);
    EXPECT_EQ(job["spec"]["seed"], 1);
    auto listed = http(dm.port(), "GET", "/v1/jobs").json();
    ASSERT_FALSE(listed["items"].empty()) << listed.dump();
    EXPECT_FALSE(listed["items"][0].contains("spec"));
    EXPECT_EQ(job["attempts"], 1);
    auto res = http(dm.port(), "GET", "/v1/results/" + id);
    ASSERT_EQ(res.status, 200) << res.body;
    auto rj = res.json();
    std::string sha = rj["payload"]["sha256"];
    EXPECT_EQ(rj["provenance"]["spec_hash"], job["spec_hash"]);
    EXPECT_EQ(rj["provenance"]["seed"], 1);
    auto p = http(dm.port(), "GET", "/v1/results/" + id + "/payload");
    ASSERT_EQ(p.status, 200);
    EXPECT_EQ(demlab::server::sha256_hex(p.body), sha);
    EXPECT_EQ(p.header("etag"), "\"" + sha + "\"");
    EXPECT_EQ(std::stoul(p.header("content-length")), p.body.size());
    auto head = http(dm.port(), "HEAD", "/v1/results/" + id + "/payload");
    EXPECT_EQ(head.status, 200);
    EXPECT_EQ(head.header("content-length"), std::to_string(p.body.size()));  // not 0
    EXPECT_TRUE(head.body.empty());
    auto part =
        http(dm.port(), "GET", "/v1/results/" + id + "/payload", "", {{"Range", "bytes=2-5"}});
    EXPECT_EQ(part.status, 206);
    EXPECT_EQ(part.body, p.body.substr(2, 4));
    EXPECT_EQ(part.header("content-range"), "bytes 2-5/" + std::to_string(p.body.size()));
    EXPECT_EQ(
        http(dm.port(), "GET", "/v1/results/" + id + "/payload", "", {{"Range", "bytes=9999-"}})
            .status,
        416);
    // A cached copy is current: its ETag, or "*" (any copy), answers 304 with no body.
    for (const std::string& inm : {"\"" + sha + "\"", std::string("*")}) {
        auto same =
            http(dm.port(), "GET", "/v1/results/" + id + "/payload", "", {{"If-None-Match", inm}});
        EXPECT_EQ(same.status, 304) << inm;
        EXPECT_TRUE(same.body.empty());
    }
    EXPECT_EQ(http(dm.port(), "GET", "/v1/results/" + id + "/payload", "",
                   {{"If-None-Match", "\"0000\""}})
                  .status,
              200);
    // Tampering with the file on disk is caught before serving, and the job is flagged.
    {
        std::ofstream f(d.path() / "payloads" / (id + ".h5"), std::ios::app);
        f << "x";
    }
    auto bad = http(dm.port(), "GET", "/v1/results/" + id + "/payload");
    EXPECT_EQ(bad.status, 500);
    EXPECT_EQ(bad.json()["code"], "demlab.system.006");
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs/" + id).json()["integrity_flag"], true);
    EXPECT_EQ(dm.terminate(), 0) << dm.log();
}

TEST(ServiceCore, CliSubmitWaitFetchAndExitCodes) {
    TempDir d;
    Daemon dm(d.path(), fake(5, 20));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string url = "http://127.0.0.1:" + std::to_string(dm.port());
    std::string cli = std::string(DEMLAB_CLI_PATH) + " --server " + url;
    {
        std::ofstream f(d.path() / "spec.json");
        f << tiny_spec(7).dump();
    }
    auto [rc, out] =
        run_command(cli + " submit " + (d.path() / "spec.json").string() + " --wait -q");
    EXPECT_EQ(rc, 0) << out;
    std::string id = out.substr(0, out.find('\n'));
    auto [rc2, out2] = run_command(cli + " fetch " + id + " -o " + (d.path() / "x.h5").string());
    EXPECT_EQ(rc2, 0);
    EXPECT_TRUE(std::filesystem::exists(d.path() / "x.h5"));
    auto [rc3, out3] = run_command(cli + " status doesnotexist 2>/dev/null");
    EXPECT_EQ(rc3, 1);
    auto [rc4, out4] = run_command(std::string(DEMLAB_CLI_PATH) +
                                   " --server http://127.0.0.1:1 status x 2>/dev/null");
    EXPECT_EQ(rc4, 3);
    auto [rc5, out5] = run_command(cli + " list --json --state succeeded");
    EXPECT_EQ(rc5, 0);
    EXPECT_NE(out5.find(id), std::string::npos);
    // export with a job id: the payload is fetched (verified) next to the output first. The
    // fake runner's payload is not HDF5, so the export itself then fails, naming the file (a real
    // payload by job id: ExportByJobIdOfARealRunReadsBack; every format in tests/interop).
    auto [rc6, out6] = run_command(cli + " export " + id + " --format csv -o " +
                                   (d.path() / "csv").string() + " 2>&1");
    EXPECT_TRUE(std::filesystem::exists(d.path() / (id + ".h5"))) << out6;
    EXPECT_EQ(rc6, 1) << out6;
    EXPECT_NE(out6.find(id + ".h5"), std::string::npos) << out6;
    auto [rc7, out7] = run_command(cli + " export nosuchjob --format csv 2>&1");
    EXPECT_EQ(rc7, 1) << out7;
    // A spec from standard input; the listing shows its label.
    auto labelled = tiny_spec(8);
    labelled["label"] = "from stdin";
    {
        std::ofstream f(d.path() / "labelled.json");
        f << labelled.dump();
    }
    auto [rc8, out8] = run_command("cat " + (d.path() / "labelled.json").string() + " | " + cli +
                                   " submit - --wait -q");
    EXPECT_EQ(rc8, 0) << out8;
    auto [rc9, out9] = run_command(cli + " list --label 'from stdin'");
    EXPECT_EQ(rc9, 0) << out9;
    EXPECT_NE(out9.find("LABEL"), std::string::npos) << out9;
    EXPECT_NE(out9.find("from stdin"), std::string::npos) << out9;
    EXPECT_EQ(out9.find(id), std::string::npos) << "the unlabelled job is filtered out: " << out9;
    // --version, and a mistyped subcommand names the one meant.
    auto [rc10, out10] = run_command(std::string(DEMLAB_CLI_PATH) + " --version");
    EXPECT_EQ(rc10, 0);
    EXPECT_EQ(out10.rfind("demlab 0.", 0), 0u) << out10;
    auto [rc11, out11] = run_command(cli + " sumbit x.json 2>&1");
    EXPECT_EQ(rc11, 3);
    EXPECT_NE(out11.find("Did you mean 'submit'?"), std::string::npos) << out11;
}

TEST(ServiceCore, ExportByJobIdOfARealRunReadsBack) {
    // The real runner on the series_II example's 400-disk packing of seed 1, pre-made in
    // tests/protocol/data/assemblies (no compaction here), sheared to 0.0004 (~2,600 steps).
    namespace fs = std::filesystem;
    const fs::path src = DEMLAB_SOURCE_DIR;
    TempDir d;
    const fs::path packings = premade_packing_cache(d.path()), out = d.path() / "out";
    fs::create_directories(out);
    Daemon dm(d.path(), {"--workers", "1", "--assembly-cache", packings.string()});
    ASSERT_TRUE(dm.start()) << dm.log();
    json spec = json::parse(std::ifstream(src / "proto/examples/valid/series_II.json"));
    spec["loading"]["gamma_max"] = 0.0004;
    spec["outputs"]["timeseries_interval"] = 0.0001;
    spec["outputs"]["profile_interval"] = 0.0002;
    spec["outputs"]["slices"] = 8;
    spec["outputs"]["snapshots"] = {0.0, 0.0004};
    const std::string id = submit(dm.port(), spec);
    ASSERT_EQ(wait_state(dm.port(), id, {"succeeded", "failed"}, 120000), "succeeded") << dm.log();

    // As a user runs it, in the output directory: each export fetches <id>.h5 there first.
    const std::string in_out = "cd '" + out.string() + "' && ";
    const std::string cli =
        std::string(DEMLAB_CLI_PATH) + " --server http://127.0.0.1:" + std::to_string(dm.port());
    for (const char* format : {"lammps-dump", "xyz", "xdmf", "csv"}) {
        auto [rc, o] =
            run_command(in_out + cli + " export " + id + " --format " + format + " 2>&1");
        EXPECT_EQ(rc, 0) << format << ": " << o;
    }
    std::ifstream payload(out / (id + ".h5"), std::ios::binary);
    std::stringstream bytes;
    bytes << payload.rdbuf();
    EXPECT_EQ(demlab::server::sha256_hex(bytes.str()),
              http(dm.port(), "GET", "/v1/results/" + id).json()["payload"]["sha256"]);

    // XYZ, CSV and the XDMF sidecar (every dataset it names) compared with the payload by h5py.
    const std::string checker =
        "/usr/bin/python3 '" + (src / "tests/interop/check_exports.py").string() + "' ";
    for (const auto& [kind, file] : std::vector<std::pair<std::string, std::string> >{
             {"xyz", id + ".xyz"}, {"csv", id + "_csv"}, {"xdmf", id + ".xdmf"}}) {
        auto [rc, o] = run_command(in_out + checker + kind + " " + id + ".h5 " + file + " 2>&1");
        EXPECT_EQ(rc, 0) << o;
        EXPECT_NE(o.find(kind + " ok"), std::string::npos) << o;
    }

    // LAMMPS reads both frames of the dump into a triclinic 2-D box (docs/interop.md's recipe).
    if (!fs::exists("/usr/bin/lmp")) GTEST_SKIP() << "/usr/bin/lmp not installed (package lammps)";
    std::ifstream dump(out / (id + ".dump"));
    std::ofstream in(out / "in.read");
    in << "dimension 2\natom_style sphere\nregion cell prism 0 1 0 1 -0.5 0.5 0 0 0\n"
       << "create_box 1 cell\n";
    for (std::string line; std::getline(dump, line);) {
        if (line != "ITEM: TIMESTEP") continue;
        std::getline(dump, line);
        in << "read_dump " << id << ".dump " << line << " x y box yes replace yes add keep\n"
           << "print \"FRAME $(count(all)) $(xy:%.17g)\"\n";
    }
    in.close();
    auto [rc, o] = run_command(in_out + "/usr/bin/lmp -in in.read -log none 2>&1");
    ASSERT_EQ(rc, 0) << o;
    std::istringstream lines(o);
    std::vector<double> tilt;
    for (std::string line; std::getline(lines, line);) {
        if (line.rfind("FRAME ", 0) != 0) continue;
        std::istringstream f(line.substr(6));
        long atoms = 0;
        double xy = 0;
        f >> atoms >> xy;
        EXPECT_EQ(atoms, 400) << line;
        tilt.push_back(xy);
    }
    ASSERT_EQ(tilt.size(), 2u) << o;
    EXPECT_GT(tilt[1], tilt[0]) << "the cell is sheared between the snapshots";
}

TEST(ServiceCore, CampaignFiltersAndPagination) {
    TempDir d;
    Daemon dm(d.path(), fake(2, 5));
    ASSERT_TRUE(dm.start()) << dm.log();
    auto r = http(dm.port(), "POST", "/v1/jobs", tiny_campaign("sweep", {2, 4, 8, 16}, 3).dump());
    ASSERT_EQ(r.status, 202) << r.body;
    json accepted = r.json();
    std::string cid = accepted["id"];
    for (const auto& id : accepted["job_ids"]) {
        EXPECT_EQ(wait_state(dm.port(), id, {"succeeded"}, 20000), "succeeded");
    }
    auto c = http(dm.port(), "GET", "/v1/campaigns/" + cid).json();
    EXPECT_EQ(c["states"]["succeeded"], 4);
    EXPECT_EQ(c["done"], true);
    auto labelled = tiny_spec(99, "III", 32);
    labelled["label"] = "lone probe";
    std::string other = submit(dm.port(), labelled);
    EXPECT_EQ(wait_state(dm.port(), other, {"succeeded"}, 20000), "succeeded");
    const auto by_label = http(dm.port(), "GET", "/v1/jobs?label=lone%20probe").json();
    ASSERT_EQ(by_label["count"], 1) << by_label.dump();
    EXPECT_EQ(by_label["items"][0]["index"]["label"], "lone probe");
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs?series=III").json()["count"], 5);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs?series=II").json()["count"], 0);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs?n=4").json()["count"], 1);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs?n=32&phi=0").json()["count"], 1);
    EXPECT_EQ(
        http(dm.port(), "GET", "/v1/jobs?campaign=" + cid + "&state=succeeded").json()["count"], 4);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs?created_after=2999-01-01T00:00:00Z").json()["count"],
              0);
    auto p1 = http(dm.port(), "GET", "/v1/jobs?limit=3").json();
    ASSERT_EQ(p1["count"], 3);
    auto p2 =
        http(dm.port(), "GET", "/v1/jobs?limit=3&cursor=" + p1["next_cursor"].get<std::string>())
            .json();
    EXPECT_EQ(p2["count"], 2);
    EXPECT_TRUE(p2["next_cursor"].is_null());
}

// GET /v1/campaigns/{id}/analysis over real payloads: a Series III campaign of two phases on the
// pre-made 400-disk packing of seed 1 is folded, binned and measured (rotations from its two
// snapshots); the ETag names the set of payloads, so asking again with it is 304.
TEST(ServiceCore, CampaignAnalysisOfARealSeriesIIICampaign) {
    namespace fs = std::filesystem;
    const fs::path src = DEMLAB_SOURCE_DIR;
    TempDir d;
    const fs::path packings = premade_packing_cache(d.path());
    Daemon dm(d.path(), {"--workers", "2", "--assembly-cache", packings.string()});
    ASSERT_TRUE(dm.start()) << dm.log();
    json base = json::parse(std::ifstream(src / "proto/examples/valid/series_III_n8.json"));
    base["loading"]["gamma_max"] = 0.0006;
    base["loading"]["n"] = 2;
    base["loading"].erase("phi");
    base["outputs"] = {{"profile_interval", 0.0001},
                       {"timeseries_interval", 0.0001},
                       {"slices", 8},
                       {"snapshots", {0.0005, 0.0006}}};
    const json campaign = {
        {"schema_version", 1},
        {"campaign",
         {{"name", "analysis"}, {"base", base}, {"sweep", {{"loading.phi", {0.0, 0.3}}}}}}};
    auto r = http(dm.port(), "POST", "/v1/jobs", campaign.dump());
    ASSERT_EQ(r.status, 202) << r.body;
    const json accepted = r.json();  // kept: a range-for over a temporary's member dangles
    const std::string cid = accepted["id"];
    ASSERT_EQ(accepted["job_ids"].size(), 2u) << r.body;
    for (const auto& id : accepted["job_ids"])
        ASSERT_EQ(wait_state(dm.port(), id, {"succeeded", "failed"}, 120000), "succeeded")
            << dm.log();

    const auto a = http(dm.port(), "GET", "/v1/campaigns/" + cid + "/analysis");
    ASSERT_EQ(a.status, 200) << a.body;
    const json j = a.json();
    EXPECT_EQ(j["campaign"], cid);
    EXPECT_EQ(j["complete"], true);
    EXPECT_EQ(j["jobs"]["analysed_payloads"], 2);
    EXPECT_EQ(j["analysed"]["III"], 2);
    EXPECT_TRUE(j["skipped"].empty()) << j["skipped"];
    const json& iii = j["series_iii"];
    EXPECT_EQ(iii["runs"], 2);
    EXPECT_GT(iii["samples"].get<int>(), 8);  // most of the 16 slices strain
    ASSERT_FALSE(iii["bins"].empty());
    EXPECT_FALSE(iii["bins"][0]["gamma"].empty());
    EXPECT_EQ(iii["rotation_ratio"]["n"], 2);
    EXPECT_TRUE(iii["rotation_ratio"]["mean"].is_number());
    EXPECT_EQ(a.body.find(d.path().string()), std::string::npos);  // no server paths

    const std::string etag = a.header("etag");
    ASSERT_FALSE(etag.empty());
    const auto again =
        http(dm.port(), "GET", "/v1/campaigns/" + cid + "/analysis", "", {{"If-None-Match", etag}});
    EXPECT_EQ(again.status, 304);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/campaigns/nosuch/analysis").status, 404);
    EXPECT_EQ(http(dm.port(), "POST", "/v1/campaigns/" + cid + "/analysis").status, 405);
}

// The analysis document says how many jobs are pending, failed or purged, so its ETag must name
// those counts too: with the payloads alone, a campaign whose pending job was then cancelled
// answered 304 to a revalidation and the client kept `complete: false` for good.
TEST(ServiceCore, CampaignAnalysisETagChangesWhenAPendingJobEnds) {
    TempDir d;
    Daemon dm(d.path(), fake(1000, 50, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    const json campaign = {
        {"schema_version", 1},
        {"campaign", {{"name", "etag"}, {"base", tiny_spec(1)}, {"sweep", {{"seed", {1, 2}}}}}}};
    auto r = http(dm.port(), "POST", "/v1/jobs", campaign.dump());
    ASSERT_EQ(r.status, 202) << r.body;
    const json accepted = r.json();
    const std::string cid = accepted["id"];
    const std::string path = "/v1/campaigns/" + cid + "/analysis";
    const auto first = http(dm.port(), "GET", path);
    ASSERT_EQ(first.status, 200) << first.body;
    EXPECT_EQ(first.json()["complete"], false);
    const std::string etag = first.header("etag");
    ASSERT_FALSE(etag.empty());
    EXPECT_EQ(http(dm.port(), "GET", path, "", {{"If-None-Match", etag}}).status, 304);
    for (const auto& id : accepted["job_ids"]) {
        const std::string job = id;
        http(dm.port(), "DELETE", "/v1/jobs/" + job);
        ASSERT_EQ(wait_state(dm.port(), job, {"cancelled"}, 20000), "cancelled");
    }
    const auto after = http(dm.port(), "GET", path, "", {{"If-None-Match", etag}});
    ASSERT_EQ(after.status, 200) << "a stale document was revalidated";
    EXPECT_EQ(after.json()["complete"], true) << after.body;
    EXPECT_EQ(after.json()["jobs"]["failed_or_cancelled"], 2) << after.body;
    EXPECT_NE(after.header("etag"), etag);
}

// --max-running-per-user: one user's jobs take at most that many workers at once (quickstart mode
// is one user). Without the cap the same three jobs do run two at a time on the two workers, so
// the test can see concurrency when there is some.
TEST(ServiceCore, RunningJobsPerUserAreCapped) {
    for (const int cap : {1, 0}) {
        TempDir d;
        auto args = fake(6, 60, 2);
        args.insert(args.end(), {"--max-running-per-user", std::to_string(cap)});
        Daemon dm(d.path(), args);
        ASSERT_TRUE(dm.start()) << dm.log();
        std::vector<std::string> ids;
        for (int seed = 1; seed <= 3; ++seed) ids.push_back(submit(dm.port(), tiny_spec(seed)));
        int most = 0;
        for (int i = 0; i < 400; ++i) {
            const auto running = http(dm.port(), "GET", "/v1/jobs?state=running").json();
            most = std::max(most, running["count"].get<int>());
            if (http(dm.port(), "GET", "/v1/jobs?state=succeeded").json()["count"] == 3) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
        }
        for (const auto& id : ids)
            EXPECT_EQ(wait_state(dm.port(), id, {"succeeded"}, 20000), "succeeded");
        if (cap == 1)
            EXPECT_EQ(most, 1) << "the cap of one running job per user was exceeded";
        else
            EXPECT_EQ(most, 2) << "without a cap both workers should have run at once";
        EXPECT_EQ(dm.terminate(), 0);
    }
}

TEST(ServiceCore, CancelQueuedAndRunning) {
    TempDir d;
    Daemon dm(d.path(), fake(100, 20, /*workers=*/1));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string a = submit(dm.port(), tiny_spec(1));
    std::string b = submit(dm.port(), tiny_spec(2));
    ASSERT_EQ(wait_state(dm.port(), a, {"running"}, 10000), "running");
    auto cb = http(dm.port(), "DELETE", "/v1/jobs/" + b);
    EXPECT_EQ(cb.status, 200);
    EXPECT_EQ(cb.json()["state"], "cancelled");
    auto ca = http(dm.port(), "DELETE", "/v1/jobs/" + a);
    EXPECT_EQ(ca.status, 202);
    EXPECT_EQ(ca.json()["state"], "cancelling");
    EXPECT_EQ(wait_state(dm.port(), a, {"cancelled"}, 10000), "cancelled");
    auto again = http(dm.port(), "DELETE", "/v1/jobs/" + a);
    EXPECT_EQ(again.status, 200);
    EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs/" + b).json()["attempts"], 0);  // never ran
    EXPECT_EQ(dm.terminate(), 0);
}

TEST(ServiceCore, CancelSurvivesKillBeforeTheWorkerNoticed) {
    TempDir d;
    // 3 s steps: the runner polls cancel only between steps, so the daemon is killed before
    // the worker acts on the cancel.
    Daemon dm(d.path(), fake(3, 3000, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string a = submit(dm.port(), tiny_spec(1));
    ASSERT_EQ(wait_state(dm.port(), a, {"running"}, 10000), "running");
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + a).status, 202);
    dm.kill9();
    Daemon dm2(d.path(), fake(3, 50, 1));
    ASSERT_TRUE(dm2.start()) << dm2.log();
    auto j = http(dm2.port(), "GET", "/v1/jobs/" + a).json();
    EXPECT_EQ(j["state"], "cancelled");
    EXPECT_FALSE(std::filesystem::exists(d.path() / "payloads" / (a + ".h5")));
}

// A kill -9 is the daemon's stop, not the jobs': a storm of them, more than --max-attempts while
// a job runs, fails no job (each resumes from its checkpoint).
TEST(ServiceCore, KillStormFailsNoJob) {
    TempDir d;
    std::vector<std::string> args = fake(20, 60, 2);
    args.insert(args.end(), {"--max-attempts", "2"});
    std::vector<std::string> ids;
    std::mt19937 rng(7);
    for (int kill = 0; kill < 8; ++kill) {
        Daemon dm(d.path(), args);
        ASSERT_TRUE(dm.start()) << dm.log();
        if (kill == 0)
            for (int i = 0; i < 6; ++i) ids.push_back(submit(dm.port(), tiny_spec(100 + i)));
        std::this_thread::sleep_for(std::chrono::milliseconds(150 + rng() % 400));
        dm.kill9();
    }
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    int most_attempts = 0;
    for (const auto& id : ids) {
        EXPECT_EQ(wait_state(dm.port(), id, {"succeeded", "failed"}, 60000), "succeeded")
            << dm.log();
        most_attempts = std::max(
            most_attempts, http(dm.port(), "GET", "/v1/jobs/" + id).json()["attempts"].get<int>());
    }
    EXPECT_GT(most_attempts, 2) << "no job was interrupted more often than --max-attempts";
}

// A job that faults its worker takes the daemon down with it; the next boot charges that job
// (and only it) from the crash record, and after --max-attempts faults it fails for good while
// the job beside it, interrupted by the same crashes, succeeds.
TEST(ServiceCore, AFaultingJobUsesUpItsAttemptsAndNoOtherJobs) {
    TempDir d;
    std::vector<std::string> args = fake(10, 50, 2);
    args.insert(args.end(), {"--max-attempts", "2", "--fake-fault-label", "poison"});
    nlohmann::json poison = tiny_spec(1);
    poison["label"] = "poison";
    std::string bad, good;
    for (int boot = 0; boot < 2; ++boot) {
        Daemon dm(d.path(), args);
        ASSERT_TRUE(dm.start()) << dm.log();
        if (boot == 0) good = submit(dm.port(), tiny_spec(2)), bad = submit(dm.port(), poison);
        EXPECT_GE(dm.wait_exit(30000), 0) << "the poison job did not fault the daemon";
    }
    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    const auto j = http(dm.port(), "GET", "/v1/jobs/" + bad).json();
    EXPECT_EQ(j["state"], "failed") << j.dump();
    EXPECT_EQ(j["error"]["code"], "demlab.system.007") << j.dump();
    EXPECT_EQ(wait_state(dm.port(), good, {"succeeded", "failed"}, 30000), "succeeded");
    EXPECT_FALSE(std::filesystem::exists(d.path() / "crashed-jobs"));  // charged, then cleared
}

TEST(ServiceCore, KillDuringRunResumesAndEqualsUninterruptedRun) {
    TempDir d;
    Daemon dm(d.path(), fake(30, 40, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string a = submit(dm.port(), tiny_spec(1));
    ASSERT_EQ(wait_state(dm.port(), a, {"running"}, 10000), "running");
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    dm.kill9();
    Daemon dm2(d.path(), fake(30, 10, 1));
    ASSERT_TRUE(dm2.start()) << dm2.log();
    ASSERT_EQ(wait_state(dm2.port(), a, {"succeeded", "failed"}, 20000), "succeeded") << dm2.log();
    auto j = http(dm2.port(), "GET", "/v1/jobs/" + a).json();
    EXPECT_EQ(j["attempts"], 2);
    auto res = http(dm2.port(), "GET", "/v1/results/" + a).json();
    EXPECT_GT(res["summary"]["resumed_from_step"].get<int>(), 0)
        << "did not resume from checkpoint";
    // The same spec run without interruption gives the same payload bytes.
    std::string b = submit(dm2.port(), tiny_spec(1), "?force=true");
    ASSERT_EQ(wait_state(dm2.port(), b, {"succeeded"}, 20000), "succeeded");
    auto pa = http(dm2.port(), "GET", "/v1/results/" + a + "/payload");
    auto pb = http(dm2.port(), "GET", "/v1/results/" + b + "/payload");
    EXPECT_EQ(pa.body, pb.body);
    // Exactly one successful attempt per job in the event log.
    std::string ev = read_events(dm2.port(), "/v1/jobs/" + a + "/events", "", 5000);
    std::size_t n = 0;
    for (auto p = ev.find("\"state\":\"succeeded\""); p != std::string::npos;
         p = ev.find("\"state\":\"succeeded\"", p + 1)) {
        ++n;
    }
    EXPECT_EQ(n, 1u);
}

TEST(ServiceCore, RealRunnerResumeEqualsUninterruptedRun) {
    // Long enough to be caught mid-run (~32,000 steps, a few seconds), with checkpoints every
    // 8,000 steps: a flush of the payload (fsync) takes a few ms, a checkpoint interval ~0.5 s.
    nlohmann::json spec = tiny_spec(1);
    spec["loading"]["gamma_max"] = 0.01;
    spec["loading"]["rate"]["inertial_number"] = 2e-4;
    spec["numerics"]["time_step_fraction"] = 0.1;  // the step count above, whatever the default
    spec["numerics"]["checkpoint_interval"] = 8000;
    // kill -9 lands after a checkpoint (a kill inside a flush resumes as well since the flush is
    // journalled: protocol_resume covers it; ".flushing" now only marks the partial's creation).
    // The window is narrow but racy, so the crash is tried up to three times.
    TempDir d;
    std::string a;
    auto ckpt_ready = [&](const std::string& id) {
        const auto partial = d.path() / "payloads" / (id + ".h5.partial");
        return std::filesystem::exists(d.path() / "checkpoints" / (id + ".ckpt")) &&
               !std::filesystem::exists(partial.string() + ".flushing");
    };
    bool interrupted = false;
    for (int attempt = 0; attempt < 3 && !interrupted; ++attempt) {
        // The packing comes from the build tree's cache: made once per build, not per attempt.
        Daemon dm(d.path(), {"--workers", "1", "--progress-interval-ms", "20", "--assembly-cache",
                             DEMLAB_TEST_CACHE});
        ASSERT_TRUE(dm.start()) << dm.log();
        spec["seed"] = 1 + attempt;
        a = submit(dm.port(), spec);
        ASSERT_EQ(wait_state(dm.port(), a, {"running", "succeeded"}, 240000), "running");
        for (int i = 0; i < 20000; ++i) {
            if (ckpt_ready(a)) {
                dm.kill9();
                interrupted = true;
                break;
            }
            if (i % 50 == 0 && http(dm.port(), "GET", "/v1/jobs/" + a).json()["state"] != "running")
                break;
            std::this_thread::sleep_for(std::chrono::milliseconds(1));
        }
    }
    ASSERT_TRUE(interrupted) << "the job always finished before the crash: no resume was seen";
    Daemon dm2(d.path(), {"--workers", "1", "--assembly-cache", DEMLAB_TEST_CACHE});
    ASSERT_TRUE(dm2.start()) << dm2.log();
    ASSERT_EQ(wait_state(dm2.port(), a, {"succeeded", "failed"}, 120000), "succeeded") << dm2.log();
    std::string b = submit(dm2.port(), spec, "?force=true");
    ASSERT_EQ(wait_state(dm2.port(), b, {"succeeded", "failed"}, 120000), "succeeded");
    auto la = http(dm2.port(), "GET", "/v1/results/" + a).json();
    auto lb = http(dm2.port(), "GET", "/v1/results/" + b).json();
    // The payload streams from disk in chunks: the bytes are the catalogued file.
    const auto whole = http(dm2.port(), "GET", "/v1/results/" + a + "/payload");
    EXPECT_GT(whole.body.size(), 512u << 10) << "too small to cross the 256 KiB chunks";
    EXPECT_EQ(demlab::server::sha256_hex(whole.body), la["payload"]["sha256"]);
    // Wall time and the per-attempt counters describe the attempt, not the result.
    auto physics_of = [](nlohmann::json s) {
        for (const char* k : {"wall_time_s", "time_breakdown_s", "steps_this_attempt",
                              "neighbour_rebuilds_this_attempt", "resumed"})
            s.erase(k);
        return s;
    };
    EXPECT_TRUE(la["summary"].value("resumed", false)) << la.dump();
    EXPECT_LT(la["summary"]["steps_this_attempt"].get<std::int64_t>(),
              la["summary"]["steps"].get<std::int64_t>());
    EXPECT_EQ(la["summary"]["steps"], lb["summary"]["steps"]);
    EXPECT_EQ(physics_of(la["summary"]), physics_of(lb["summary"]));
    // Dataset-by-dataset equality through the data endpoint.
    auto list_a = http(dm2.port(), "GET", "/v1/results/" + a + "/data").json();
    auto list_b = http(dm2.port(), "GET", "/v1/results/" + b + "/data").json();
    ASSERT_TRUE(list_a["datasets"].is_array()) << list_a.dump();
    ASSERT_EQ(list_a["datasets"].size(), list_b["datasets"].size());
    ASSERT_FALSE(list_a["datasets"].empty());
    for (const auto& ds : list_a["datasets"]) {
        std::string path = ds["path"];
        if (!path.empty() && path[0] == '/') path.erase(0, 1);
        auto da = http(dm2.port(), "GET", "/v1/results/" + a + "/data/" + path).json();
        auto db = http(dm2.port(), "GET", "/v1/results/" + b + "/data/" + path).json();
        EXPECT_EQ(da["data"], db["data"]) << path;
    }
    // Dataset answers carry an ETag (the payload is immutable): a revalidation is a 304, and a
    // repeated slice (served from the dataset cache) equals the first.
    const std::string slice = "/v1/results/" + a + "/data/timeseries/sigma21?rows=1:4";
    const auto first = http(dm2.port(), "GET", slice);
    ASSERT_EQ(first.status, 200) << first.body;
    ASSERT_FALSE(first.header("etag").empty());
    EXPECT_EQ(http(dm2.port(), "GET", slice).body, first.body);
    EXPECT_EQ(http(dm2.port(), "GET", slice, "", {{"If-None-Match", first.header("etag")}}).status,
              304);
    EXPECT_NE(http(dm2.port(), "GET", slice + "&format=csv").header("etag"), first.header("etag"));
    // The CLI takes h5py's absolute path and its CSV starts with a "name [units]" header.
    std::string units;
    for (const auto& ds : list_a["datasets"])
        if (ds["path"] == "/timeseries/sigma21") units = ds["units"];
    ASSERT_FALSE(units.empty());
    auto [rc, csv] = run_command(std::string(DEMLAB_CLI_PATH) +
                                 " --server http://127.0.0.1:" + std::to_string(dm2.port()) +
                                 " data " + a + " /timeseries/sigma21 --rows 0:3 --csv");
    EXPECT_EQ(rc, 0) << csv;
    EXPECT_EQ(csv.substr(0, csv.find('\n')), "sigma21 [" + units + "]") << csv;
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;
    // A finished job shows where its run ended, not its last throttled progress sample.
    EXPECT_EQ(http(dm2.port(), "GET", "/v1/jobs/" + a).json()["strain"],
              la["summary"]["gamma_final"]);
}

TEST(ServiceCore, SigtermDrainsRequeuesAndRestartCompletes) {
    TempDir d;
    Daemon dm(d.path(), fake(20, 200, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string a = submit(dm.port(), tiny_spec(1));
    ASSERT_EQ(wait_state(dm.port(), a, {"running"}, 10000), "running");
    // Past its first step, so that the drain has work to keep (a drain that reached the runner
    // before any step requeued it at step 0, and the restart could not show a resume).
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    for (;;) {
        const auto step = http(dm.port(), "GET", "/v1/jobs/" + a).json()["step"];
        if (step.is_number() && step.get<int>() >= 1) break;
        ASSERT_LT(std::chrono::steady_clock::now(), deadline) << "no step reported";
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::thread t([&] { EXPECT_EQ(dm.terminate(), 0); });
    // While draining, submissions get 503 (the runner is mid-step for up to 200 ms).
    bool saw_503 = false;
    for (int i = 0; i < 40 && !saw_503; ++i) {
        auto r = http(dm.port(), "POST", "/v1/jobs", tiny_spec(2).dump());
        if (r.status == 503) {
            saw_503 = true;
            EXPECT_EQ(r.json()["code"], "demlab.system.003");
        }
        if (r.status == 0) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    t.join();
    EXPECT_TRUE(saw_503);
    Daemon dm2(d.path(), fake(20, 5, 1));
    ASSERT_TRUE(dm2.start()) << dm2.log();
    ASSERT_EQ(wait_state(dm2.port(), a, {"succeeded"}, 20000), "succeeded");
    auto res = http(dm2.port(), "GET", "/v1/results/" + a).json();
    EXPECT_GT(res["summary"]["resumed_from_step"].get<int>(), 0);
}

// A drain on a full disk: the catalog cannot commit the running job's requeue, nor anything
// else. The daemon must still exit by itself (the failed commit escaped the worker thread and
// aborted it), and the next boot, on a disk with room, requeues the attempt and finishes it.
// The full disk is RLIMIT_FSIZE lowered on the running daemon: a write past 4 KiB then fails
// with EFBIG (SIGXFSZ is ignored, a disposition the daemon inherits), so no WAL frame fits.
TEST(ServiceCore, DrainOnAFullDiskExitsAndTheNextBootFinishesTheJob) {
    TempDir d;
    std::string a;
    {
        struct IgnoreSigxfsz {
            void (*old)(int) = std::signal(SIGXFSZ, SIG_IGN);
            ~IgnoreSigxfsz() { std::signal(SIGXFSZ, old); }
        } ignore;
        Daemon dm(d.path(), fake(400, 10, 1));
        ASSERT_TRUE(dm.start()) << dm.log();
        a = submit(dm.port(), tiny_spec(1));
        ASSERT_EQ(wait_state(dm.port(), a, {"running"}, 10000), "running");
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        const rlimit full{4096, 4096};
        ASSERT_EQ(::prlimit(dm.pid(), RLIMIT_FSIZE, &full, nullptr), 0) << std::strerror(errno);
        const int rc = dm.terminate();
        EXPECT_TRUE(rc >= 0 && rc < 128) << "demlabd died of signal " << rc - 128 << ":\n"
                                         << dm.log();
    }
    Daemon dm2(d.path(), fake(400, 1, 1));
    ASSERT_TRUE(dm2.start()) << dm2.log();
    EXPECT_EQ(wait_state(dm2.port(), a, {"succeeded", "failed", "cancelled"}, 30000), "succeeded")
        << http(dm2.port(), "GET", "/v1/jobs/" + a).body;
}

TEST(ServiceCore, EventsResumeFromLastEventIdAndSurviveRestart) {
    TempDir d;
    Daemon dm(d.path(), fake(5, 20));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string a = submit(dm.port(), tiny_spec(1));
    std::string all = read_events(dm.port(), "/v1/jobs/" + a + "/events", "", 10000);
    ASSERT_NE(all.find("\"state\":\"succeeded\""), std::string::npos);
    // Take the id of the second event, then resume after it.
    std::vector<long> ids;
    for (auto p = all.find("id: "); p != std::string::npos; p = all.find("id: ", p + 1)) {
        ids.push_back(std::stol(all.substr(p + 4)));
    }
    ASSERT_GE(ids.size(), 3u);
    EXPECT_TRUE(std::is_sorted(ids.begin(), ids.end()));
    dm.terminate();
    Daemon dm2(d.path(), fake(5, 20));
    ASSERT_TRUE(dm2.start());
    std::string rest =
        read_events(dm2.port(), "/v1/jobs/" + a + "/events", std::to_string(ids[1]), 10000);
    EXPECT_EQ(rest.find("id: " + std::to_string(ids[1]) + "\n"), std::string::npos);
    EXPECT_NE(rest.find("id: " + std::to_string(ids[2]) + "\n"), std::string::npos);
    EXPECT_NE(rest.find("\"state\":\"succeeded\""), std::string::npos);
}

TEST(ServiceCore, PythonClientSubmitWaitListFetch) {
    if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
    TempDir d;
    Daemon dm(d.path(), fake(5, 20));
    ASSERT_TRUE(dm.start()) << dm.log();
    std::string src = DEMLAB_SOURCE_DIR;
    // DEMLABD: the check adds users at its end (401/403 by type) with this binary.
    auto [rc, out] = run_command("DEMLAB_SERVER=http://127.0.0.1:" + std::to_string(dm.port()) +
                                 " DEMLABD=" + DEMLABD_PATH + " /usr/bin/python3 " + src +
                                 "/tests/service/python_client_check.py " + src +
                                 "/client/python " + d.path().string() + " 2>&1");
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("python client ok"), std::string::npos) << out;
}

// The Python client over a real payload: datasets as numpy arrays of the listing's shapes, equal
// to the fetched HDF5 file (64 disks, a few seconds; the packing from the build's cache).
TEST(ServiceCore, PythonClientReadsRealDatasetsAsArrays) {
    if (!std::filesystem::exists("/usr/bin/python3")) GTEST_SKIP() << "no /usr/bin/python3";
    TempDir d;
    Daemon dm(d.path(), {"--workers", "1", "--assembly-cache", DEMLAB_TEST_CACHE});
    ASSERT_TRUE(dm.start()) << dm.log();
    const std::string src = DEMLAB_SOURCE_DIR;
    auto [rc, out] =
        run_command("DEMLAB_SERVER=http://127.0.0.1:" + std::to_string(dm.port()) +
                    " /usr/bin/python3 " + src + "/tests/service/python_client_real_check.py " +
                    src + "/client/python " + d.path().string() + " 2>&1");
    if (rc == 77) GTEST_SKIP() << out;
    EXPECT_EQ(rc, 0) << out;
    EXPECT_NE(out.find("python client real ok"), std::string::npos) << out;
}
