// A run interrupted (cancel after a checkpoint) and resumed gives the same payload datasets as an
// uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <sstream>

#include "dem/simulation.hpp"
#include "run/assembly_source.hpp"
#include "spec/experiment_spec.hpp"
#include "store/fault_injection.hpp"
#include "store/payload_reader.hpp"
#include "store/payload_writer.hpp"
#include "support/forked_child.hpp"
#include "support/run_support.hpp"

using namespace demlab;

TEST(Resume, CancelledAndResumedRunEqualsUninterruptedRun) {
    auto spec = test::example("series_III_n8");
    spec["loading"]["n"] = 2;
    spec["numerics"]["checkpoint_interval"] = 1000;
    const auto canonical = test::canonical(spec);
    test::QuietControl straight;
    const auto a = test::scratch("resume_a");
    test::run_spec(canonical, a, straight);

    const auto b = test::scratch("resume_b");
    test::QuietControl interrupted;
    interrupted.cancel_after_experiment = straight.experiment_reports / 2;
    EXPECT_THROW(test::run_spec(canonical, b, interrupted), run::Cancelled);
    EXPECT_TRUE(std::filesystem::exists(b.string() + ".ckpt"));
    test::QuietControl again;
    const auto r = test::run_spec(canonical, b, again);
    EXPECT_TRUE(r.summary["resumed"].get<bool>());

    auto ra = store::PayloadReader::open(a), rb = store::PayloadReader::open(b);
    std::size_t compared = 0;
    for (const auto& d : ra.list()) {
        ASSERT_TRUE(rb.has_dataset(d.path)) << d.path;
        if (d.path.rfind("/timeseries/", 0) != 0 && d.path.rfind("/profiles/", 0) != 0) continue;
        EXPECT_EQ(ra.read(d.path).data, rb.read(d.path).data) << d.path;
        ++compared;
    }
    EXPECT_GT(compared, 20u);
}

// A kill inside the payload flush of a checkpoint (the fault hook kills the run half-way through
// writing the flush's journal into the partial, and, in the second case, before the journal is
// written) resumes from the checkpoint before it, not from zero, and ends with an uninterrupted
// run's datasets. Before the journalled flush the partial was refused ("checkpoint not used,
// starting again: ... .partial.flushing exists, the file may be torn").
TEST(Resume, KillInsideACheckpointFlushResumesFromThePreviousCheckpoint) {
    auto spec = test::example("series_III_n8");
    spec["loading"]["n"] = 2;
    spec["numerics"]["checkpoint_interval"] = 1000;
    const auto canonical = test::canonical(spec);
    test::QuietControl straight;
    const auto a = test::scratch("flush_kill_a");
    const auto uninterrupted = test::run_spec(canonical, a, straight);

    for (const char* point : {"2", "2:early"}) {
        SCOPED_TRACE(point);
        const auto b = test::scratch(std::string("flush_kill_b") + (point[1] ? "_early" : ""));
        const int status = test::wait_status_of_child([&] {
            store::arm_faults(store::kill_in_flush(point));  // the second checkpoint's flush
            test::QuietControl doomed;
            test::run_spec(canonical, b, doomed);
        });
        ASSERT_TRUE(test::killed_by_sigkill(status))
            << "the run was not killed inside a flush (exit status " << WEXITSTATUS(status) << ")";
        ASSERT_TRUE(std::filesystem::exists(b.string() + ".ckpt"));

        struct Notices : test::QuietControl {
            void on_notice(const std::string& m) override { notices += m + "\n"; }
            std::string notices;
        } again;
        const auto r = test::run_spec(canonical, b, again);
        EXPECT_EQ(again.notices.find("checkpoint not used"), std::string::npos) << again.notices;
        EXPECT_TRUE(r.summary["resumed"].get<bool>()) << r.summary.dump();
        EXPECT_LT(r.summary["steps_this_attempt"].get<std::int64_t>(),
                  r.summary["steps"].get<std::int64_t>());
        EXPECT_EQ(r.summary["steps"], uninterrupted.summary["steps"]);
        for (const auto& f : store::partial_files_for(b))
            EXPECT_FALSE(std::filesystem::exists(f)) << f;

        auto ra = store::PayloadReader::open(a), rb = store::PayloadReader::open(b);
        std::size_t compared = 0;
        ASSERT_EQ(ra.list().size(), rb.list().size());
        for (const auto& d : ra.list()) {
            ASSERT_TRUE(rb.has_dataset(d.path)) << d.path;
            if (d.dtype == "uint8") continue;  // blobs: none in a payload, and read() refuses them
            EXPECT_EQ(ra.read(d.path).data, rb.read(d.path).data) << d.path;
            ++compared;
        }
        EXPECT_GT(compared, 20u);
    }
}

// Stored and cached packings outlive a change of the DEM state's layout: a packing saved in layout
// 2 (before the contact flags of the body forces; data/state_layout_2, a cache file of recipe 1)
// must restore as it is, not be made again (minutes at 10,020 disks) or be reported unknown (a
// stored assembly); so must the committed cache files of today's layout.
TEST(Resume, PackingsSavedInTheOlderStateLayoutStillRestore) {
    int old_layout = 0, files = 0;
    for (const char* dir : {"assemblies", "state_layout_2"}) {
        for (const auto& e :
             std::filesystem::directory_iterator(std::filesystem::path(DEMLAB_TEST_DATA) / dir)) {
            if (e.path().extension() != ".h5") continue;
            ++files;
            const auto blob = store::PayloadReader::open(e.path()).read_blob("/assembly/dem_state");
            std::uint32_t version = 0;
            ASSERT_GE(blob.size(), 12u);
            std::memcpy(&version, blob.data() + 8, sizeof version);  // after the 8-byte magic
            if (version == 2) ++old_layout;
            const auto sim = dem::Simulation::restore_state(blob, 1);
            EXPECT_GT(sim.size(), 0u) << e.path();
            EXPECT_TRUE(sim.touching().empty()) << e.path();  // no body forces in a packing
        }
    }
    EXPECT_EQ(files, 7);
    EXPECT_GT(old_layout, 0);  // the older layout's path is exercised
}

// A cancel (or a drain, or a wall-time limit: the same poll) while the packing is being made ends
// the run as cancelled, not as a failed compaction: run::Cancelled is a runtime_error, and the
// generator's catch-all had filed it as demlab.numerics.004 "cancelled".
TEST(Resume, ACancelDuringAssemblyGenerationIsACancel) {
    nlohmann::json spec = test::example("series_I");
    spec["assembly"]["generate"]["particles"] = 64;  // a packing no test has made: generated here
    spec["seed"] = 9001;
    test::QuietControl control;
    control.cancel = true;
    try {
        test::run_spec(test::canonical(spec), test::scratch("cancel_in_assembly"), control);
        FAIL() << "the run was not cancelled";
    } catch (const run::Cancelled&) {
        SUCCEED();
    } catch (const run::RunError& e) {
        FAIL() << "filed as " << e.code() << ": " << e.what();
    }
}

namespace {
// A packing no other test makes, generated in a cache of its own.
struct Generated {
    spec::ExperimentSpec spec;
    nlohmann::json canonical;
    std::filesystem::path cache;
};

Generated fresh_generation(const std::string& name) {
    nlohmann::json raw = test::example("series_I");
    raw["assembly"]["generate"]["particles"] = 100;
    raw["seed"] = 9003;
    Generated g;
    g.canonical = test::canonical(raw);
    g.spec = spec::parse_experiment(g.canonical);
    g.cache = std::filesystem::path(DEMLAB_TEST_CACHE) / (name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(g.cache);
    return g;
}

const run::GenerationCheckpointing kEvery1000Steps{0.0, 1000};

void expect_same_packing(const run::PreparedAssembly& a, const run::PreparedAssembly& b) {
    EXPECT_EQ(a.id, b.id);
    EXPECT_EQ(a.sim.save_state(), b.sim.save_state());
    EXPECT_EQ(a.metadata, b.metadata);
}

// Prepares the packing of `spec` in a child that kills itself (SIGKILL) at the `at`-th progress
// call; returns the child's wait status.
int prepare_killed_at(const spec::ExperimentSpec& spec, const std::filesystem::path& cache,
                      int at) {
    return test::wait_status_of_child([&] {
        int calls = 0;
        run::prepare_assembly(
            spec, cache, 1,
            [&](const std::string&, std::int64_t) {
                if (++calls == at) ::raise(SIGKILL);
            },
            0, kEvery1000Steps);
    });
}
}  // namespace

// A kill -9 during assembly generation (the child kills itself from its progress callback, half-way
// through the generation) loses at most one checkpoint interval: the next attempt resumes from
// <cache>/<id>.gen.ckpt and ends with the packing (id, DEM state, metadata, cache file) of an
// uninterrupted generation, having run fewer steps, and removes the checkpoint. Before, every
// kill restarted the generation from zero (250 s at 10,020 disks), and repeated restarts failed
// the job.
TEST(Resume, AKillDuringAssemblyGenerationResumesItsGeneration) {
    const Generated straight = fresh_generation("gen_straight");
    int calls = 0;
    const auto reference = run::prepare_assembly(
        straight.spec, straight.cache, 1, [&](const std::string&, std::int64_t) { ++calls; }, 0,
        kEvery1000Steps);
    EXPECT_EQ(reference.generation_steps_resumed, 0);
    EXPECT_FALSE(
        std::filesystem::exists(run::generation_checkpoint_path(straight.cache, reference.id)));
    ASSERT_GT(calls, 20);

    const Generated killed = fresh_generation("gen_killed");
    const int status = prepare_killed_at(killed.spec, killed.cache, calls / 2);
    ASSERT_TRUE(test::killed_by_sigkill(status))
        << "the generation was not killed (exit status " << WEXITSTATUS(status) << ")";
    const auto ckpt = run::generation_checkpoint_path(killed.cache, reference.id);
    ASSERT_TRUE(std::filesystem::exists(ckpt));

    const auto resumed =
        run::prepare_assembly(killed.spec, killed.cache, 1, {}, 0, kEvery1000Steps);
    expect_same_packing(reference, resumed);
    const auto total = reference.metadata.at("steps").get<std::int64_t>();
    EXPECT_GT(resumed.generation_steps_resumed, 0);
    EXPECT_LT(resumed.generation_steps_resumed, total);
    EXPECT_FALSE(std::filesystem::exists(ckpt));
    const auto stored = [&](const Generated& g) {
        return store::PayloadReader::open(g.cache / (reference.id + ".h5"))
            .read_blob("/assembly/dem_state");
    };
    EXPECT_EQ(stored(straight), stored(killed));
    std::filesystem::remove_all(straight.cache);
    std::filesystem::remove_all(killed.cache);
}

// A cancel or a drain during generation ends the run cancelled and keeps the generation's work: a
// checkpoint is written at the stop, whatever the interval, and the next attempt resumes from it.
TEST(Resume, AStopDuringAssemblyGenerationKeepsItsWork) {
    const Generated straight = fresh_generation("gen_stop_straight");
    const auto reference = run::prepare_assembly(straight.spec, straight.cache, 1, {});

    const Generated stopped = fresh_generation("gen_stopped");
    test::QuietControl control;
    control.cancel_after = 3;  // the generation reports as it begins, then every 2,000 steps
    run::Options o;
    o.payload = test::scratch("gen_stopped");
    o.assembly_cache = stopped.cache;
    o.generation_checkpoint_s = 3600;  // no checkpoint but the stop's
    EXPECT_THROW(run::execute(stopped.canonical, o, control), run::Cancelled);
    const auto ckpt = run::generation_checkpoint_path(stopped.cache, reference.id);
    ASSERT_TRUE(std::filesystem::exists(ckpt));

    const auto resumed = run::prepare_assembly(stopped.spec, stopped.cache, 1, {});
    expect_same_packing(reference, resumed);
    // It goes on from where it stopped: at or after the step of the last report it made.
    ASSERT_GT(control.last.step, 0);
    EXPECT_GE(resumed.generation_steps_resumed, control.last.step);
    EXPECT_FALSE(std::filesystem::exists(ckpt));
    std::filesystem::remove_all(straight.cache);
    std::filesystem::remove_all(stopped.cache);
}

namespace {
// A 10 x 10 grid of disks that do not touch, as xyr text: its equilibration compresses it to p0,
// some 40 progress calls, in a cache of its own.
struct Imported {
    spec::ExperimentSpec spec;
    std::filesystem::path cache;
};

Imported loose_import(const std::string& name) {
    std::ostringstream xyr;
    xyr.precision(17);
    xyr << "# demlab xyr 1\nbox 11 11 0\nparticles 100\n";
    for (int k = 0; k < 100; ++k)
        xyr << (k % 10) * 1.1 + 0.55 << ' ' << (k / 10) * 1.1 + 0.55 << ' ' << 0.42 + 0.03 * (k % 4)
            << '\n';
    nlohmann::json raw = test::example("series_I");
    raw["assembly"] = {{"import", {{"format", "xyr"}, {"content", xyr.str()}}}};
    Imported i;
    i.spec = spec::parse_experiment(test::canonical(raw));
    i.cache = std::filesystem::path(DEMLAB_TEST_CACHE) / (name + "-" + std::to_string(::getpid()));
    std::filesystem::remove_all(i.cache);
    return i;
}
}  // namespace

// A kill -9 during an import's equilibration loses at most one checkpoint interval, as in a
// generation: the next attempt goes on from <cache>/import-<hash>.gen.ckpt and ends in the state
// of an uninterrupted equilibration, bit for bit, and removes the checkpoint.
TEST(Resume, AKillDuringAnImportsEquilibrationGoesOnFromItsCheckpoint) {
    const Imported straight = loose_import("import_straight");
    int calls = 0;
    const auto reference = run::prepare_assembly(
        straight.spec, straight.cache, 1, [&](const std::string&, std::int64_t) { ++calls; }, 0,
        kEvery1000Steps);
    EXPECT_EQ(reference.generation_steps_resumed, 0);
    const std::string key = run::imported_assembly_key(straight.spec);
    EXPECT_FALSE(std::filesystem::exists(run::generation_checkpoint_path(straight.cache, key)));
    ASSERT_GT(calls, 20);

    const Imported killed = loose_import("import_killed");
    const int status = prepare_killed_at(killed.spec, killed.cache, calls / 2);
    ASSERT_TRUE(test::killed_by_sigkill(status))
        << "the equilibration was not killed (exit status " << WEXITSTATUS(status) << ")";
    const auto ckpt = run::generation_checkpoint_path(killed.cache, key);
    ASSERT_TRUE(std::filesystem::exists(ckpt));

    const auto resumed =
        run::prepare_assembly(killed.spec, killed.cache, 1, {}, 0, kEvery1000Steps);
    expect_same_packing(reference, resumed);
    EXPECT_GT(resumed.generation_steps_resumed, 0);
    EXPECT_FALSE(std::filesystem::exists(ckpt));
    const auto stored = [&](const Imported& i) {
        return store::PayloadReader::open(i.cache / (key + ".h5")).read_blob("/assembly/dem_state");
    };
    EXPECT_EQ(stored(straight), stored(killed));
    std::filesystem::remove_all(straight.cache);
    std::filesystem::remove_all(killed.cache);
}

// A cancel or drain at the check that finds the import at rest keeps that state at rest; the next
// attempt must take it as it is. Relaxed for another check interval, it ended in other bits than
// an uninterrupted equilibration, under the same cache id.
TEST(Resume, AStopAtTheLastCheckOfAnImportsEquilibrationKeepsItsBits) {
    const Imported straight = loose_import("import_last_straight");
    int calls = 0;
    const auto reference = run::prepare_assembly(
        straight.spec, straight.cache, 1, [&](const std::string&, std::int64_t) { ++calls; }, 0,
        kEvery1000Steps);
    ASSERT_GT(calls, 2);

    const Imported stopped = loose_import("import_last_stopped");
    int mine = 0;
    EXPECT_THROW(run::prepare_assembly(
                     stopped.spec, stopped.cache, 1,
                     [&](const std::string&, std::int64_t) {
                         if (++mine == calls) throw run::Cancelled();
                     },
                     0, kEvery1000Steps),
                 run::Cancelled);
    const std::string key = run::imported_assembly_key(stopped.spec);
    ASSERT_TRUE(std::filesystem::exists(run::generation_checkpoint_path(stopped.cache, key)));
    const auto resumed =
        run::prepare_assembly(stopped.spec, stopped.cache, 1, {}, 0, kEvery1000Steps);
    EXPECT_GT(resumed.generation_steps_resumed, 0);
    expect_same_packing(reference, resumed);
    std::filesystem::remove_all(straight.cache);
    std::filesystem::remove_all(stopped.cache);
}
