// The assembly cache and the job directories under a real demlabd and the real runner (issue 26,
// cache hygiene): one generation per packing however many jobs want it, a waiting job stays
// cancellable and drainable, an ended job's generation checkpoint goes once no job needs it, and
// what killed writes left behind is swept at start, never a file someone is still using.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <thread>

#include "harness.hpp"
#include "store/file_lock.hpp"
#include "test_util.hpp"

using namespace demlab::test;
using nlohmann::json;
namespace fs = std::filesystem;

namespace {

constexpr const char* kWaiting = "assembly: waiting for another job's generation";

// A Series III job on a FIRE packing of `particles` disks of `seed` (not in any cache).
json packing_spec(int particles, int seed, int n) {
    json s = tiny_spec(seed, "III", n);
    s["assembly"]["generate"] = {{"particles", particles}, {"relaxation", "fire"}};
    s["numerics"]["checkpoint_interval"] = 2000;
    return s;
}

std::vector<std::string> real_args(const fs::path& cache, int workers) {
    return {"--workers", std::to_string(workers), "--progress-interval-ms",
            "20",        "--assembly-cache",      cache.string()};
}

std::string submit(std::uint16_t port, const json& spec) {
    const Reply r = http(port, "POST", "/v1/jobs", spec.dump());
    EXPECT_EQ(r.status, 202) << r.body;
    return r.json().value("id", "");
}

// Polls the job until its stage starts with `stage`; false at the timeout.
bool wait_stage(std::uint16_t port, const std::string& id, const std::string& stage,
                int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
        const json now = http(port, "GET", "/v1/jobs/" + id).json()["stage"];
        if (now.is_string() && now.get<std::string>().rfind(stage, 0) == 0) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return false;
}

// The files of `dir` whose names end with `suffix`.
std::vector<fs::path> files_ending(const fs::path& dir, const std::string& suffix) {
    std::vector<fs::path> out;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().ends_with(suffix)) out.push_back(e.path());
    return out;
}

bool wait_for_file(const fs::path& dir, const std::string& suffix, int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
        if (!files_ending(dir, suffix).empty()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
}

// The packing id of `spec` as the daemon names it in its cache: generate it once, alone.
std::string packing_id_of(const json& spec) {
    TempDir d;
    const fs::path cache = d.path() / "packings";
    Daemon dm(d.path(), real_args(cache, 1));
    EXPECT_TRUE(dm.start()) << dm.log();
    const std::string id = submit(dm.port(), spec);
    EXPECT_EQ(wait_state(dm.port(), id, {"succeeded", "failed"}, 120000), "succeeded");
    const auto made = files_ending(cache, ".json");
    return made.size() == 1 ? made[0].stem().string() : "";
}

void write_file(const fs::path& p, const std::string& text) {
    std::ofstream(p, std::ios::binary) << text;
}

// A pid no process has now: a child's, once reaped.
pid_t dead_pid() {
    const pid_t pid = ::fork();
    if (pid == 0) ::_exit(0);
    int st = 0;
    ::waitpid(pid, &st, 0);
    return pid;
}

}  // namespace

// Two jobs that need the same packing, not yet made, at the same moment: the second waits for
// the first's generation and reads the stored packing. Both used to generate it, and the second
// one's store failed on the first's open partial (job.retry, an attempt charged, "H5Fcreate
// failed ... unable to truncate a file which is already open").
TEST(ServiceCache, TwoJobsOfOnePackingGenerateItOnce) {
    TempDir d;
    const fs::path cache = d.path() / "packings";
    Daemon dm(d.path(), real_args(cache, 2));
    ASSERT_TRUE(dm.start()) << dm.log();
    const std::string a = submit(dm.port(), packing_spec(128, 1, 2));
    const std::string b = submit(dm.port(), packing_spec(128, 1, 4));
    for (const auto& id : {a, b}) {
        ASSERT_EQ(wait_state(dm.port(), id, {"succeeded", "failed"}, 120000), "succeeded")
            << dm.log();
        EXPECT_EQ(http(dm.port(), "GET", "/v1/jobs/" + id).json()["attempts"], 1) << dm.log();
    }
    const std::string events = read_events(dm.port(), "/v1/jobs/" + a + "/events", "", 5000) +
                               read_events(dm.port(), "/v1/jobs/" + b + "/events", "", 5000);
    EXPECT_NE(events.find(kWaiting), std::string::npos) << "neither job waited for the other";
    EXPECT_EQ(dm.log().find("job.retry"), std::string::npos) << dm.log();
    for (const char* path : {"assembly/x", "assembly/r"})
        EXPECT_EQ(http(dm.port(), "GET", "/v1/results/" + a + "/data/" + path).json()["data"],
                  http(dm.port(), "GET", "/v1/results/" + b + "/data/" + path).json()["data"]);
    EXPECT_EQ(files_ending(cache, ".h5").size(), 1u);
    EXPECT_TRUE(files_ending(cache, ".lock").empty()) << "the lock file stayed";
    EXPECT_TRUE(files_ending(cache, ".gen.ckpt").empty());
}

// A job waiting for another's generation (here the test holds the packing's lock) is still a
// running job: a cancel ends it `cancelled`, a drain requeues it, never `failed`; once the lock
// is free it makes the packing itself.
TEST(ServiceCache, AJobWaitingForAPackingIsCancelledOrRequeuedNeverFailed) {
    const json spec = packing_spec(64, 2, 2);
    const std::string packing = packing_id_of(spec);
    ASSERT_EQ(packing.size(), 64u);
    TempDir d;
    const fs::path cache = d.path() / "packings";
    fs::create_directories(cache);
    auto held = demlab::store::FileLock::try_acquire(cache / (packing + ".lock"));
    ASSERT_TRUE(held.has_value());
    std::string requeued;
    {
        Daemon dm(d.path(), real_args(cache, 2));
        ASSERT_TRUE(dm.start()) << dm.log();
        const std::string cancelled = submit(dm.port(), spec);
        ASSERT_TRUE(wait_stage(dm.port(), cancelled, kWaiting, 30000)) << dm.log();
        EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + cancelled).status, 202);
        EXPECT_EQ(wait_state(dm.port(), cancelled, {"cancelled", "failed"}, 10000), "cancelled")
            << dm.log();
        requeued = submit(dm.port(), packing_spec(64, 2, 4));
        ASSERT_TRUE(wait_stage(dm.port(), requeued, kWaiting, 30000)) << dm.log();
        EXPECT_EQ(dm.terminate(), 0) << dm.log();
    }
    held.reset();
    Daemon dm(d.path(), real_args(cache, 2));
    ASSERT_TRUE(dm.start()) << dm.log();
    const json job = http(dm.port(), "GET", "/v1/jobs/" + requeued).json();
    EXPECT_TRUE(job["error"].is_null()) << job.dump();
    EXPECT_EQ(wait_state(dm.port(), requeued, {"succeeded", "failed"}, 120000), "succeeded")
        << dm.log();
    EXPECT_TRUE(fs::exists(cache / (packing + ".h5")));
}

// An ended job's generation checkpoint stays while a queued job needs the same packing (it goes
// on from it), and goes when the last job that needed it ends; it stayed in the cache forever.
TEST(ServiceCache, AGenerationCheckpointGoesWhenNoJobNeedsItAnyMore) {
    TempDir d;
    const fs::path cache = d.path() / "packings";
    Daemon dm(d.path(), real_args(cache, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    // Stiff contacts, slow by design: 1,000 disks at kn/p0 = 1e5 take 7.8 million generation
    // steps (about 3 minutes in a Release build), far longer than the test.
    const auto slow = [](int n) {
        json s = packing_spec(1000, 1, n);
        s["assembly"]["generate"]["relaxation"] = "local_damping";
        s["material"] = {{"stiffness", {{"kn_over_p0", 1e5}}}};
        return s;
    };
    const std::string first = submit(dm.port(), slow(2));
    const std::string second = submit(dm.port(), slow(4));  // queued behind it
    ASSERT_TRUE(wait_for_file(cache, ".gen.ckpt", 60000)) << dm.log();
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + first).status, 202);
    ASSERT_EQ(wait_state(dm.port(), first, {"cancelled", "failed"}, 20000), "cancelled");
    EXPECT_EQ(files_ending(cache, ".gen.ckpt").size(), 1u) << "the queued job needs it";
    ASSERT_EQ(wait_state(dm.port(), second, {"running"}, 20000), "running");
    ASSERT_TRUE(wait_stage(dm.port(), second, "assembly: ", 60000)) << dm.log();
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + second).status, 202);
    ASSERT_EQ(wait_state(dm.port(), second, {"cancelled", "failed"}, 20000), "cancelled");
    EXPECT_TRUE(files_ending(cache, ".gen.ckpt").empty()) << "no job needs it any more";
    EXPECT_TRUE(files_ending(cache, ".lock").empty());
}

// At start the daemon removes what killed writes left: atomic-write temporaries of dead
// processes (payloads/, checkpoints/, the cache), generation checkpoints no job needs, packing
// lock files and partial stores nobody holds; it keeps what a live process may still be writing
// (a live pid's temporary, one newer than the start, a packing whose lock is held).
TEST(ServiceCache, StartSweepsWhatKilledWritesLeftAndNothingInUse) {
    TempDir d;
    const fs::path cache = d.path() / "packings";
    for (const auto& dir : {d.path() / "payloads", d.path() / "checkpoints", cache})
        fs::create_directories(dir);
    const std::string dead = std::to_string(dead_pid());
    const std::string alive = std::to_string(::getpid());
    const std::string p1(64, 'a'), p2(64, 'b');
    const std::vector<fs::path> stale = {
        d.path() / "checkpoints" / ("j1.ckpt.tmp." + dead + ".0"),
        d.path() / "payloads" / ("j1.h5.tmp." + dead + ".3"),
        cache / (p1 + ".gen.ckpt.tmp." + dead + ".7"),
        cache / (p1 + ".gen.ckpt"),  // no job generates this packing
        cache / (p1 + ".lock"),
        cache / (p1 + ".h5.partial"),
        cache / (p1 + ".h5.partial.flushing"),
    };
    const std::vector<fs::path> kept = {
        d.path() / "checkpoints" / ("j2.ckpt.tmp." + alive + ".0"),
        d.path() / "checkpoints" / ("j3.ckpt.tmp." + dead + ".1"),  // newer than the start
        d.path() / "checkpoints" / "j4.ckpt",
        d.path() / "checkpoints" / "notes.tmp.12ab.txt",
        cache / (p2 + ".h5.partial"),  // its generation holds the lock
        cache / (p2 + ".gen.ckpt"),
    };
    for (const auto& p : stale) write_file(p, "x");
    for (const auto& p : kept) write_file(p, "x");
    fs::last_write_time(kept[1], fs::file_time_type::clock::now() + std::chrono::hours(1));
    auto held = demlab::store::FileLock::try_acquire(cache / (p2 + ".lock"));
    ASSERT_TRUE(held.has_value());
    Daemon dm(d.path(), {"--runner", "fake", "--assembly-cache", cache.string()});
    ASSERT_TRUE(dm.start()) << dm.log();
    for (const auto& p : stale) EXPECT_FALSE(fs::exists(p)) << p << " stayed";
    for (const auto& p : kept) EXPECT_TRUE(fs::exists(p)) << p << " was removed";
    EXPECT_NE(dm.log().find("daemon.swept"), std::string::npos) << dm.log();
}

// The stored Series IV stages stay within --stage-cache-bytes: the start removes the least
// recently used beyond it (and logs cache.trimmed), and keeps them all within the default bound.
// Nothing bounded them before: their keys hold the code version, so every upgrade left its own.
TEST(ServiceCache, StartKeepsTheStoredStagesWithinTheirBound) {
    TempDir d;
    const fs::path cache = d.path() / "packings";
    fs::create_directories(cache);
    const std::string newer = "prefix-" + std::string(64, 'e'),
                      older = "uniform-" + std::string(64, 'f') + "-000000001234";
    for (const auto& stem : {newer, older}) {
        write_file(cache / (stem + ".ckpt"), std::string(600, 'x'));
        write_file(cache / (stem + ".h5.partial"), std::string(400, 'x'));
    }
    const auto now = fs::file_time_type::clock::now();
    fs::last_write_time(cache / (older + ".ckpt"), now - std::chrono::hours(2));
    fs::last_write_time(cache / (newer + ".ckpt"), now - std::chrono::hours(1));
    write_file(cache / (std::string(64, 'a') + ".h5"), std::string(5000, 'x'));  // a packing
    {
        Daemon dm(d.path(), {"--runner", "fake", "--assembly-cache", cache.string()});
        ASSERT_TRUE(dm.start()) << dm.log();
        EXPECT_EQ(dm.log().find("cache.trimmed"), std::string::npos) << dm.log();
    }
    for (const auto& stem : {newer, older}) EXPECT_TRUE(fs::exists(cache / (stem + ".ckpt")));
    Daemon dm(d.path(), {"--runner", "fake", "--assembly-cache", cache.string(),
                         "--stage-cache-bytes", "1500"});
    ASSERT_TRUE(dm.start()) << dm.log();
    EXPECT_TRUE(fs::exists(cache / (newer + ".ckpt")));
    EXPECT_TRUE(fs::exists(cache / (newer + ".h5.partial")));
    EXPECT_FALSE(fs::exists(cache / (older + ".ckpt")));
    EXPECT_FALSE(fs::exists(cache / (older + ".h5.partial")));
    EXPECT_TRUE(fs::exists(cache / (std::string(64, 'a') + ".h5")));
    EXPECT_NE(dm.log().find("cache.trimmed"), std::string::npos) << dm.log();
}

namespace {
// A Series III job on an imported grid of side x side disks that do not touch: its equilibration
// to p0 runs for seconds, and two such jobs with different n share one equilibrated packing.
json loose_import_spec(int side, int n) {
    std::ostringstream xyr;
    xyr.precision(17);
    const double pitch = 1.1, box = side * pitch;
    xyr << "# demlab xyr 1\nbox " << box << ' ' << box << " 0\nparticles " << side * side << '\n';
    for (int k = 0; k < side * side; ++k)
        xyr << (k % side) * pitch + 0.55 << ' ' << (k / side) * pitch + 0.55 << ' '
            << 0.42 + 0.03 * (k % 4) << '\n';
    json s = tiny_spec(1, "III", n);
    s["assembly"] = {{"import", {{"format", "xyr"}, {"content", xyr.str()}}}};
    return s;
}
}  // namespace

// An import's equilibration checkpoints as a generation does: a cancel keeps its work for a
// queued job of the same file and material, and the checkpoint goes when the last job that
// needed it ends. The cache hygiene knew only generated packings.
TEST(ServiceCache, AnImportsEquilibrationCheckpointGoesWhenNoJobNeedsItAnyMore) {
    TempDir d;
    const fs::path cache = d.path() / "packings";
    Daemon dm(d.path(), real_args(cache, 1));
    ASSERT_TRUE(dm.start()) << dm.log();
    const std::string first = submit(dm.port(), loose_import_spec(40, 2));
    const std::string second = submit(dm.port(), loose_import_spec(40, 4));  // queued behind it
    ASSERT_TRUE(wait_stage(dm.port(), first, "assembly: import", 60000)) << dm.log();
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + first).status, 202);
    ASSERT_EQ(wait_state(dm.port(), first, {"cancelled", "failed"}, 20000), "cancelled");
    const auto kept = files_ending(cache, ".gen.ckpt");
    ASSERT_EQ(kept.size(), 1u) << "the cancel kept no checkpoint, or the queued job's went";
    EXPECT_EQ(kept[0].filename().string().rfind("import-", 0), 0u) << kept[0];
    ASSERT_EQ(wait_state(dm.port(), second, {"running"}, 20000), "running");
    ASSERT_TRUE(wait_stage(dm.port(), second, "assembly: import", 60000)) << dm.log();
    EXPECT_EQ(http(dm.port(), "DELETE", "/v1/jobs/" + second).status, 202);
    ASSERT_EQ(wait_state(dm.port(), second, {"cancelled", "failed"}, 20000), "cancelled");
    EXPECT_TRUE(files_ending(cache, ".gen.ckpt").empty()) << "no job needs it any more";
}
