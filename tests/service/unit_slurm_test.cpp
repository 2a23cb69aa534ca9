// The Slurm executor's pure pieces, without a cluster: state mapping, squeue/scontrol parsing,
// the sbatch argument vector, the batch script, option checks, the run files and the claim cap.
// tests/cluster/ runs the whole executor against a real Slurm.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "catalog/catalog.hpp"
#include "job/run_files.hpp"
#include "jobs/slurm_cli.hpp"
#include "jobs/slurm_executor.hpp"
#include "jobs/slurm_job_files.hpp"
#include "test_util.hpp"

using namespace demlab::server;
using namespace demlab::server::jobs;
using namespace demlab::job;
namespace fs = std::filesystem;

TEST(Slurm, StatesFoldOntoWhatTheExecutorDoes) {
    EXPECT_EQ(slurm_phase("PENDING"), SlurmPhase::pending);
    EXPECT_EQ(slurm_phase("REQUEUED"), SlurmPhase::pending);
    EXPECT_EQ(slurm_phase("RUNNING"), SlurmPhase::running);
    EXPECT_EQ(slurm_phase("COMPLETING"), SlurmPhase::running);
    EXPECT_EQ(slurm_phase("COMPLETED"), SlurmPhase::completed);
    EXPECT_EQ(slurm_phase("FAILED"), SlurmPhase::failed);
    EXPECT_EQ(slurm_phase("OUT_OF_MEMORY"), SlurmPhase::failed);
    EXPECT_EQ(slurm_phase("TIMEOUT"), SlurmPhase::timeout);
    EXPECT_EQ(slurm_phase("NODE_FAIL"), SlurmPhase::node_fail);
    EXPECT_EQ(slurm_phase("CANCELLED by 0"), SlurmPhase::cancelled);
    EXPECT_EQ(slurm_phase("PREEMPTED"), SlurmPhase::cancelled);
    EXPECT_EQ(slurm_phase("WHATEVER"), SlurmPhase::unknown);
    EXPECT_FALSE(is_terminal(SlurmPhase::pending));
    EXPECT_FALSE(is_terminal(SlurmPhase::running));
    EXPECT_FALSE(is_terminal(SlurmPhase::unknown));
    EXPECT_TRUE(is_terminal(SlurmPhase::node_fail));
}

TEST(Slurm, ParsesSqueueAndScontrol) {
    auto rows = parse_squeue(
        "12|demlab-j1-1|RUNNING|None\n13|demlab-j2-2|PENDING|Resources\n\n"
        "garbage\n14|x|COMPLETED|\n");
    ASSERT_EQ(rows.size(), 3u);
    EXPECT_EQ(rows[0].slurm_id, "12");
    EXPECT_EQ(rows[0].name, "demlab-j1-1");
    EXPECT_EQ(rows[1].state, "PENDING");
    EXPECT_EQ(rows[1].reason, "Resources");
    EXPECT_EQ(rows[2].reason, "");
    EXPECT_EQ(parse_scontrol_state("JobId=5 JobName=x JobState=NODE_FAIL Reason=None\n"),
              "NODE_FAIL");
    EXPECT_EQ(parse_scontrol_state("nothing"), "");
}

TEST(Slurm, SbatchGetsAnArgumentVectorNotAShellLine) {
    SbatchRequest r;
    r.script = "/d/slurm/j1/attempt-1.sh";
    r.job_name = "demlab-j1-1";
    r.workdir = "/d/slurm/j1";
    r.output = "/d/slurm/j1/attempt-1.out";
    r.partition = "long";
    r.time_limit = "1-00:00:00";
    r.cpus = 4;
    r.extra = {"--mem=2G"};
    auto a = sbatch_argv(r);
    EXPECT_EQ(a.front(), "sbatch");
    EXPECT_EQ(a.back(), r.script);
    auto has = [&](const std::string& x) { return std::find(a.begin(), a.end(), x) != a.end(); };
    EXPECT_TRUE(has("--parsable"));
    EXPECT_TRUE(has("--no-requeue"));
    EXPECT_TRUE(has("--cpus-per-task=4"));
    EXPECT_TRUE(has("--partition=long"));
    EXPECT_TRUE(has("--time=1-00:00:00"));
    EXPECT_TRUE(has("--mem=2G"));
    EXPECT_FALSE(has("--account="));  // unset options are left out, not sent empty
}

TEST(Slurm, BatchScriptQuotesPathsAndWritesTheExitFile) {
    SlurmJobPaths p("/data/it's here", "j1");
    BatchScriptOptions o;
    o.demlab_binary = "/opt/demlab/bin/demlab";
    o.assembly_cache = "/data/it's here/assemblies";
    o.max_steps = 1000;
    std::string s = batch_script(p, "j1", 2, o);
    EXPECT_EQ(s.rfind("#!/bin/bash\n", 0), 0u);
    EXPECT_NE(s.find("'/data/it'\\''s here/slurm/j1/spec.json'"), std::string::npos) << s;
    EXPECT_NE(s.find("--checkpoint '/data/it'\\''s here/checkpoints/j1.ckpt'"), std::string::npos);
    EXPECT_NE(s.find("--result-file '/data/it'\\''s here/slurm/j1/result-2.json'"),
              std::string::npos);
    EXPECT_NE(s.find("--max-steps 1000"), std::string::npos);
    EXPECT_NE(s.find("exit-2.json"), std::string::npos);
    EXPECT_EQ(shell_quote("a'b"), "'a'\\''b'");
    EXPECT_EQ(slurm_job_name("j1", 3), "demlab-j1-3");
}

TEST(Slurm, BadOptionsNameTheFlag) {
    SlurmOptions o;
    o.demlab_binary = "/usr/local/bin/demlab";
    EXPECT_EQ(validate(o), "");
    for (const char* t : {"30", "30:00", "2:00:00", "1-0", "1-00:00", "1-00:00:00", "UNLIMITED"}) {
        o.time_limit = t;
        EXPECT_EQ(validate(o), "") << t;
    }
    for (const char* t : {"soon", "1:2:3:4", ":30", "1-2-3", "-1"}) {
        o.time_limit = t;
        EXPECT_NE(validate(o).find("--slurm-time-limit"), std::string::npos) << t;
    }
    o.time_limit = "";
    o.partition = "a;rm -rf";
    EXPECT_NE(validate(o).find("--slurm-partition"), std::string::npos);
    o.partition = "";
    o.demlab_binary = "demlab";
    EXPECT_NE(validate(o).find("--slurm-demlab"), std::string::npos);
    o.demlab_binary = "/bin/demlab";
    o.sbatch_args = {"mem=2G"};
    EXPECT_NE(validate(o).find("--slurm-sbatch-arg"), std::string::npos);
}

TEST(Slurm, RunFilesRoundTrip) {
    demlab::test::TempDir d;
    demlab::run::Progress p;
    p.fraction = 0.25;
    p.step = 100;
    p.planned_steps = 400;
    p.stage = "shear";
    write_text_atomically(d.path() / "p.json", progress_to_json(p).dump(), false);
    auto j = read_json_file(d.path() / "p.json");
    ASSERT_TRUE(j);
    auto q = progress_from_json(*j);
    EXPECT_EQ(q.step, 100);
    EXPECT_EQ(q.stage, "shear");
    EXPECT_DOUBLE_EQ(q.fraction, 0.25);
    EXPECT_FALSE(read_json_file(d.path() / "missing.json"));
    write_text_atomically(d.path() / "torn.json", "{\"outcome\": \"succ", true);
    EXPECT_FALSE(read_json_file(d.path() / "torn.json"));
    auto f = result_failed("demlab.numerics.004", "user", "bad");
    EXPECT_EQ(f["outcome"], "failed");
    EXPECT_EQ(f["kind"], "user");
}

TEST(Slurm, RunCommandCapturesOutputAndTimesOut) {
    auto r = run_command({"sh", "-c", "echo out; echo err >&2; exit 3"}, 5000);
    EXPECT_EQ(r.exit_code, 3);
    EXPECT_EQ(r.out, "out\n");
    EXPECT_EQ(r.err, "err\n");
    auto t = run_command({"sleep", "5"}, 100);
    EXPECT_TRUE(t.timed_out);
    EXPECT_FALSE(t.ok());
    auto missing = run_command({"/nonexistent/sbatch"}, 1000);
    EXPECT_FALSE(missing.ok());
}

TEST(Slurm, ClaimSkipsOwnersAtTheirClusterCap) {
    demlab::test::TempDir d;
    catalog::Catalog cat(d.path() / "c.sqlite", {});
    for (const char* owner : {"ann", "bob"}) {
        catalog::SubmitRequest req;
        req.owner = owner;
        catalog::NewJob j;
        j.canonical_spec = {{"owner", owner}};
        j.spec_hash = std::string(owner) + "-hash";
        req.jobs = {j, j};
        req.make_response = [](auto&, auto&, auto&) { return catalog::StoredResponse{}; };
        cat.submit(req);
    }
    auto c1 = cat.claim_next("b1", 1000, {"ann"});
    ASSERT_TRUE(c1);
    EXPECT_EQ(c1->job.owner, "bob");
    auto c2 = cat.claim_next("b1", 1000, {"ann", "bob"});
    EXPECT_FALSE(c2);
    cat.set_executor_ref(c1->job.id, c1->attempt, "slurm:42");
    auto act = cat.active_attempts();
    ASSERT_EQ(act.size(), 1u);
    EXPECT_EQ(act[0].job_id, c1->job.id);
    EXPECT_EQ(act[0].executor_ref.value_or(""), "slurm:42");
    EXPECT_EQ(act[0].attempt, 1);
}
