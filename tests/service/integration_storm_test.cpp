// A kill -9 storm through the real demlabd and the real runner (issue 26, "Tests that must
// exist"): a 20-job campaign whose packings are in no cache, killed with SIGKILL at 20 or more
// seeded random moments (inside assembly generation, inside shear, inside payload flushes) and
// restarted each time. Every job must succeed, every payload must match its catalog SHA-256, and
// every dataset must equal, bit for bit, that of an uninterrupted run of the same campaign by a
// daemon of its own with a cache of its own (so the packings' generation is compared too).
#include <gtest/gtest.h>

#include <chrono>
#include <csignal>
#include <cstdlib>
#include <iostream>
#include <map>
#include <random>
#include <set>
#include <thread>

#include "common/sha256.hpp"
#include "harness.hpp"
#include "test_util.hpp"

using namespace demlab::test;
using nlohmann::json;

namespace {

using Clock = std::chrono::steady_clock;

// Ten packings of 64-150 disks (FIRE: 0.2-0.5 s each to generate in Release), each sheared by
// two jobs that differ in loading.n and sit side by side in the queue: with two workers the two
// ask for the packing at the same moment. A checkpoint every 2,500 steps (about 10 per job's
// shear, 40 per generation) makes flushes and checkpoint writes frequent.
json storm_campaign() {
    const std::vector<std::pair<int, int>> packings = {{64, 1},  {80, 1},  {112, 1}, {128, 2},
                                                       {128, 4}, {112, 4}, {150, 3}, {150, 4},
                                                       {112, 5}, {64, 6}};
    json particles = json::array(), seeds = json::array(), ns = json::array();
    for (const auto& [n, seed] : packings)
        for (int periods : {2, 4}) {
            particles.push_back(n);
            seeds.push_back(seed);
            ns.push_back(periods);
        }
    json base = {
        {"series", "III"},
        {"assembly", {{"generate", {{"relaxation", "fire"}}}}},
        {"loading", {{"gamma_max", 0.01}, {"phi", 0.0}, {"rate", {{"inertial_number", 1e-4}}}}},
        {"outputs", {{"profile_interval", 0.001}, {"timeseries_interval", 0.0005}, {"slices", 8}}},
        {"numerics", {{"checkpoint_interval", 2500}}}};
    return {{"schema_version", 1},
            {"campaign",
             {{"name", "kill storm"},
              {"base", base},
              {"sweep",
               {{"assembly.generate.particles", particles}, {"seed", seeds}, {"loading.n", ns}}},
              {"mode", "zip"}}}};
}

std::vector<std::string> storm_args(const std::filesystem::path& cache) {
    // --max-attempts 2: a daemon-wide stop must never count against a job.
    return {"--workers",
            "2",
            "--progress-interval-ms",
            "20",
            "--assembly-cache",
            cache.string(),
            "--max-attempts",
            "2",
            "--test-faults-from-environment"};
}

struct Campaign {
    std::string id;
    std::vector<std::string> jobs;
};

Campaign submit_campaign(std::uint16_t port) {
    const Reply r = http(port, "POST", "/v1/jobs", storm_campaign().dump());
    EXPECT_EQ(r.status, 202) << r.body;
    Campaign c;
    const json j = r.json();
    c.id = j.value("id", "");
    for (const auto& id : j.value("job_ids", json::array())) c.jobs.push_back(id);
    return c;
}

bool campaign_done(std::uint16_t port, const std::string& id) {
    const Reply r = http(port, "GET", "/v1/campaigns/" + id);
    return r.status == 200 && r.json().value("done", false);
}

// Waits until every job of the campaign has ended; false at the timeout.
bool wait_campaign(std::uint16_t port, const std::string& id, int timeout_s) {
    const auto deadline = Clock::now() + std::chrono::seconds(timeout_s);
    while (Clock::now() < deadline) {
        if (campaign_done(port, id)) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
    return false;
}

// The stages of the running jobs ("assembly: ...", "shear"), as the daemon last reported them.
std::vector<std::string> running_stages(std::uint16_t port) {
    std::vector<std::string> stages;
    const json list = http(port, "GET", "/v1/jobs?state=running&limit=20", "", {}, 2000).json();
    if (!list.is_object()) return stages;
    for (const auto& j : list.value("items", json::array()))
        if (j["stage"].is_string()) stages.push_back(j["stage"]);
    return stages;
}

// Every dataset of a result, by path (what GET /v1/results/{id}/data/{path} answers).
std::map<std::string, json> datasets_of(std::uint16_t port, const std::string& job) {
    std::map<std::string, json> out;
    const json list = http(port, "GET", "/v1/results/" + job + "/data").json();
    for (const auto& ds : list.value("datasets", json::array())) {
        std::string path = ds["path"];
        if (!path.empty() && path[0] == '/') path.erase(0, 1);
        out[path] = http(port, "GET", "/v1/results/" + job + "/data/" + path).json()["data"];
    }
    return out;
}

// Files the storm must not leave behind once every job has succeeded: stray temporaries of an
// atomic write, generation checkpoints, packing locks, partial payloads, job checkpoints.
std::vector<std::string> leftovers(const std::filesystem::path& data,
                                   const std::filesystem::path& cache) {
    std::vector<std::string> found;
    for (const auto& dir : {data / "payloads", data / "checkpoints", cache}) {
        std::error_code ec;
        for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
            const std::string name = e.path().filename().string();
            const bool stray = name.find(".tmp.") != std::string::npos ||
                               name.find(".partial") != std::string::npos ||
                               name.ends_with(".gen.ckpt") || name.ends_with(".lock") ||
                               (dir != cache && name.ends_with(".ckpt"));
            if (stray) found.push_back(e.path().string());
        }
    }
    return found;
}

}  // namespace

TEST(ServiceStorm, KillNineStormDuringARealCampaignFailsNoJobAndChangesNoDataset) {
    const auto t0 = Clock::now();
    auto seconds_since = [](Clock::time_point t) {
        return std::chrono::duration<double>(Clock::now() - t).count();
    };
    // The uninterrupted campaign first, by a daemon and a cache of its own: its wall time sets
    // the pace of the kills, so that they spread over the whole campaign on any machine (a
    // Release build, ASan, a loaded CI runner).
    TempDir ref_dir;
    Daemon ref(ref_dir.path(), storm_args(ref_dir.path() / "packings"));
    ASSERT_TRUE(ref.start()) << ref.log();
    const Campaign rc = submit_campaign(ref.port());
    ASSERT_EQ(rc.jobs.size(), 20u);
    ASSERT_TRUE(wait_campaign(ref.port(), rc.id, 600)) << ref.log();
    const double campaign_s = seconds_since(t0);
    for (const auto& id : rc.jobs)
        ASSERT_EQ(http(ref.port(), "GET", "/v1/jobs/" + id).json()["state"], "succeeded") << id;

    TempDir d;
    const auto cache = d.path() / "packings";  // fresh: every packing is generated, and killed
    const auto args = storm_args(cache);
    std::mt19937 rng(26);
    // Kills at seeded random moments, 30 on average over the campaign's length, until it is over
    // (36 at most; a daemon then finishes it): they reach every stage of most jobs.
    auto next_moment = [&] {
        const double mean_ms = 1000.0 * campaign_s / 30.0;
        return std::chrono::milliseconds(
            static_cast<int>(mean_ms * (0.5 + static_cast<double>(rng() % 1000) / 1000.0)));
    };
    Campaign c;
    int kills = 0, in_assembly = 0, in_shear = 0, in_flush = 0;
    for (int boot = 0; kills < 36; ++boot) {
        // Every third boot kills itself inside its k-th journalled payload commit (the flush of a
        // checkpoint, or a packing's store): a moment no timer hits reliably.
        const bool in_a_flush = boot % 3 == 2;
        if (in_a_flush)
            ::setenv("DEMLAB_FAULT_KILL_IN_FLUSH", std::to_string(1 + rng() % 6).c_str(), 1);
        Daemon dm(d.path(), args);
        const bool started = dm.start();
        ::unsetenv("DEMLAB_FAULT_KILL_IN_FLUSH");
        ASSERT_TRUE(started) << dm.log();
        if (boot == 0) {
            c = submit_campaign(dm.port());
            ASSERT_EQ(c.jobs.size(), 20u);
        }
        const auto moment = next_moment();
        if (in_a_flush && dm.wait_exit(static_cast<int>(3 * moment.count())) == 128 + SIGKILL) {
            ++in_flush;
            ++kills;
            continue;
        }
        if (!in_a_flush) std::this_thread::sleep_for(moment);
        const std::vector<std::string> stages = running_stages(dm.port());
        if (campaign_done(dm.port(), c.id)) break;
        dm.kill9();
        ++kills;
        for (const auto& s : stages) {
            if (s.rfind("assembly", 0) == 0) ++in_assembly;
            if (s == "shear") ++in_shear;
        }
    }
    EXPECT_GE(kills, 20) << "the campaign ended before 20 kills";
    EXPECT_GT(in_assembly, 0) << "no kill came during a generation";
    EXPECT_GT(in_shear, 0) << "no kill came during a shear";
    EXPECT_GT(in_flush, 0) << "no kill came inside a flush";
    const double storm_s = seconds_since(t0) - campaign_s;

    Daemon dm(d.path(), args);
    ASSERT_TRUE(dm.start()) << dm.log();
    ASSERT_TRUE(wait_campaign(dm.port(), c.id, 600)) << dm.log();
    const json states = http(dm.port(), "GET", "/v1/campaigns/" + c.id).json()["states"];
    EXPECT_EQ(states.value("succeeded", 0), 20) << states.dump() << dm.log();
    std::set<std::string> interrupted;
    for (std::size_t i = 0; i < c.jobs.size(); ++i) {
        const std::string& id = c.jobs[i];
        const json job = http(dm.port(), "GET", "/v1/jobs/" + id).json();
        ASSERT_EQ(job["state"], "succeeded") << job.dump() << dm.log();
        if (job["attempts"].get<int>() > 1) interrupted.insert(id);
        const json res = http(dm.port(), "GET", "/v1/results/" + id).json();
        const Reply payload = http(dm.port(), "GET", "/v1/results/" + id + "/payload");
        ASSERT_EQ(payload.status, 200) << id;
        EXPECT_EQ(demlab::server::sha256_hex(payload.body), res["payload"]["sha256"]) << id;
        const auto got = datasets_of(dm.port(), id);
        const auto want = datasets_of(ref.port(), rc.jobs[i]);
        ASSERT_FALSE(got.empty()) << id << ": the payload did not open";
        ASSERT_EQ(got.size(), want.size()) << id;
        for (const auto& [path, data] : want) {
            const auto it = got.find(path);
            ASSERT_NE(it, got.end()) << id << " has no " << path;
            EXPECT_EQ(it->second, data) << id << " (member " << i << "): " << path;
        }
    }
    EXPECT_GE(interrupted.size(), 12u) << "the kills should reach most of the campaign's jobs";
    EXPECT_EQ(leftovers(d.path(), cache), std::vector<std::string>{});
    std::cout << "kill storm: " << kills << " kills (" << in_assembly << " jobs in generation, "
              << in_shear << " in shear, " << in_flush << " inside a flush), " << interrupted.size()
              << " of 20 jobs interrupted; uninterrupted campaign " << campaign_s << " s, storm "
              << storm_s << " s, total " << seconds_since(t0) << " s\n";
}
