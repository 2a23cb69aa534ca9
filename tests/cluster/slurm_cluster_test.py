#!/usr/bin/python3
"""demlabd's Slurm executor against a real single-node Slurm started on this machine.

Starts a private munged (own key and socket), slurmctld and slurmd (own ports, state and spool
dirs in a temp dir; NodeName = `hostname -s`), then checks:
  1. a small campaign run through Slurm gives payloads whose datasets equal, byte for byte, those
     of the same jobs run by the threads executor;
  2. per-user cap: never more of one user's jobs in the cluster than --slurm-max-jobs-per-user;
  3. restarting demlabd (SIGKILL) mid-campaign loses nothing and runs nothing twice;
  4. a drain (SIGTERM) leaves the cluster's jobs running, the data dir then refuses
     --executor threads, and a cancel sent to the next daemon reaches Slurm (scancel: the
     Slurm job ends CANCELLED, demlab says cancelled, and its partial payload and checkpoint
     are removed);
  5. killing slurmd (and the job's processes: the node dies) during a job: Slurm ends it
     NODE_FAIL, demlabd reports the failure (demlab.system.010) and resubmits; the new attempt
     resumes from the checkpoint and its payload equals an uninterrupted run's.
Every daemon it started is stopped by process id at the end. Exit 77 (ctest SKIP) only when Slurm
or munge is missing or cannot start here. Stdlib only, plus h5py/numpy for the comparison.
"""
import argparse
import atexit
import json
import os
import shutil
import signal
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from slurm_local import (Cluster, Demlabd, Failure, check, cleanup, datasets,  # noqa: E402
                         log, run, skip, tiny_spec, wait_for)

# ---------------------------------------------------------------- the test


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--demlabd", required=True)
    ap.add_argument("--demlab", required=True)
    a = ap.parse_args()

    if os.geteuid() != 0:
        skip("a private Slurm needs root here (SlurmUser=root, munged via runuser)")
    for tool in ("munged", "mungekey", "slurmctld", "slurmd", "sbatch", "squeue", "scontrol",
                 "scancel", "sinfo", "runuser", "sqlite3"):
        if not shutil.which(tool) and not os.path.exists(f"/usr/sbin/{tool}"):
            skip(f"{tool} is not installed (scripts/setup installs slurmctld slurmd "
                 f"slurm-client munge)")
    os.environ["PATH"] = os.environ.get("PATH", "") + ":/usr/sbin:/sbin"
    try:
        import h5py  # noqa: F401
    except ImportError:
        skip("python3-h5py is missing (scripts/setup installs it)")

    root = tempfile.mkdtemp(prefix="demlab-cluster-")
    cl = Cluster(root)
    ok = False
    try:
        # Slurm first: slurmctld needs ~3 s before it schedules; the calibration run overlaps.
        cl.start()
        cache = os.path.join(root, "assemblies")
        base = tiny_spec(0.004)
        calib_json = os.path.join(root, "calibrate.json")
        with open(calib_json, "w") as f:
            json.dump(base, f)
        # Builds the shared assembly cache (every job below reuses its packing) and measures
        # this build's speed, so the long jobs last seconds under ASan and Release alike.
        res = os.path.join(root, "calibrate.result.json")
        run([a.demlab, "run", calib_json, "-o", os.path.join(root, "calibrate.h5"),
             "--assembly-cache", cache, "--result-file", res], timeout=120)
        sm = json.load(open(res))["summary"]
        shear_s = sm["wall_time_s"] - sm["time_breakdown_s"]["assembly"]
        steps_per_s = sm["steps"] / max(shear_s, 1e-3)
        steps_per_gamma = sm["steps"] / base["loading"]["gamma_max"]
        log(f"calibration: {sm['steps']} shear steps in {shear_s:.2f} s "
            f"(+{sm['time_breakdown_s']['assembly']:.1f} s to build the shared packing)")

        def long_spec(seconds, n, checkpoints=0):
            s = json.loads(json.dumps(base))
            s["seed"] = base["seed"]  # the same packing: a cache hit
            s["loading"]["n"] = n  # a distinct spec per use
            gamma = seconds * steps_per_s / steps_per_gamma
            if gamma > 0.5:  # slower shearing instead (steps per strain ~ 1 / inertial number)
                s["loading"]["rate"]["inertial_number"] = 1e-3 * 0.5 / gamma
                gamma = 0.5
            s["loading"]["gamma_max"] = round(gamma, 5)
            if checkpoints:
                steps = int(seconds * steps_per_s)
                s["numerics"] = {"checkpoint_interval": max(100, steps // checkpoints)}
            return s

        campaign = {"schema_version": 1,
                    "campaign": {"name": "cluster", "base": base, "mode": "product",
                                 "sweep": {"loading.n": [2, 4, 6]}}}
        nodefail = long_spec(6.0, 3, checkpoints=10)
        cancel_spec = long_spec(60.0, 8)

        wait_for("the Slurm node to be idle", lambda: cl.sinfo_state() == "idle", 20, 0.2)
        log("slurm is up")

        env = dict(cl.env, ASAN_OPTIONS=os.environ.get("ASAN_OPTIONS", "detect_leaks=1"))
        common = ["--assembly-cache", cache, "--max-attempts", "3"]
        threads = Demlabd(a.demlabd, os.path.join(root, "threads"),
                          common + ["--executor", "threads", "--workers", "2"], env, "threads")
        base_ids = threads.submit(campaign) + threads.submit(nodefail)

        # A relative cache path (the daemon runs in `root`): the batch scripts must still get
        # absolute paths, since they run in their job directories on the node.
        slurm_args = ["--assembly-cache", "assemblies", "--max-attempts", "3",
                      "--executor", "slurm", "--slurm-partition", "demlab",
                               "--slurm-cpus", "1", "--slurm-poll-ms", "200",
                               "--slurm-time-limit", "10:00", "--slurm-max-jobs-per-user", "2",
                               "--slurm-exit-grace-ms", "500", "--slurm-demlab", a.demlab]
        sdata = os.path.join(root, "slurm-data")
        # Bad configuration is refused with the flag named.
        bad = run([a.demlabd, "--data", sdata, "--executor", "slurm", "--slurm-time-limit",
                   "soon", "--slurm-demlab", a.demlab], env=env, check_rc=False)
        check(bad.returncode == 2 and "--slurm-time-limit" in bad.stderr,
              "a bad --slurm-time-limit is refused naming the flag")
        bad = run([a.demlabd, "--data", sdata, "--port", "0", "--executor", "slurm",
                   "--slurm-partition", "nosuch", "--slurm-demlab", a.demlab], env=env,
                  check_rc=False, timeout=30)
        check(bad.returncode == 3 and "--slurm-partition" in bad.stderr,
              "an unknown --slurm-partition is refused naming the flag")

        # --- 1-3: campaign through Slurm, demlabd killed mid-campaign
        d = Demlabd(a.demlabd, sdata, slurm_args, env, "slurm-a", cwd=root)
        ids = d.submit(campaign)
        check(len(ids) == 3, "campaign of 3 jobs accepted")
        # Kill -9 once the first job has reached Slurm: its result lands while no daemon runs.
        wait_for("a campaign job in Slurm", lambda: any(
            n.startswith("demlab-") for _, n, _ in cl.squeue()), 20, 0.05)
        in_cluster = sum(1 for _, n, s in cl.squeue() if n.startswith("demlab-") and
                         s in ("PENDING", "RUNNING"))
        check(in_cluster <= 2, f"per-user cap: {in_cluster} <= 2 jobs of the user in Slurm")
        d.kill(signal.SIGKILL)
        log("demlabd killed (SIGKILL) mid-campaign")
        time.sleep(1.5)
        d = Demlabd(a.demlabd, sdata, slurm_args, env, "slurm-b", cwd=root)
        for jid in ids:
            j = d.wait_state(jid, ("succeeded", "failed", "cancelled"), 60)
            check(j["state"] == "succeeded", f"{jid} succeeded through Slurm")
            check(j["attempts"] == 1, f"{jid} ran once (attempts {j['attempts']})")
        script = open(os.path.join(sdata, "slurm", ids[0], "attempt-1.sh")).read()
        check(f"--assembly-cache '{cache}'" in script,
              "the batch script names the shared cache by its absolute path")
        names = [n for _, n, _ in cl.squeue() if n.startswith("demlab-")]
        for jid in ids:
            mine = [n for n in names if n.startswith(f"demlab-{jid}-")]
            check(len(mine) == 1, f"{jid}: exactly one Slurm job ({mine})")

        # --- 4: cancel reaches Slurm
        (cid,) = d.submit(cancel_spec)
        wait_for("the long job to run", lambda: d.job(cid)["progress"] > 0 or
                 (d.job(cid)["stage"] or "").startswith("shear"), 30, 0.2)
        # SIGTERM leaves cluster jobs running; the data dir then refuses the threads executor
        # (it would run the job a second time), and a new slurm daemon adopts the job.
        d.kill(signal.SIGTERM)
        sj = [s for _, n, s in cl.squeue() if n == f"demlab-{cid}-1"]
        check(sj == ["RUNNING"], f"the job kept running in Slurm across a drain ({sj})")
        bad = run([a.demlabd, "--data", sdata, "--port", "0", "--executor", "threads"], env=env,
                  check_rc=False, timeout=30)
        check(bad.returncode == 3 and "still running under Slurm" in bad.stderr,
              "--executor threads is refused while the data dir's jobs run in Slurm")
        d = Demlabd(a.demlabd, sdata, slurm_args, env, "slurm-c", cwd=root)
        st, body = d.http("DELETE", f"/v1/jobs/{cid}")
        check(st in (200, 202), f"cancel accepted ({st} {body.get('state')})")
        j = d.wait_state(cid, ("cancelled", "failed", "succeeded"), 30)
        check(j["state"] == "cancelled", "the job is cancelled in demlab")
        sj = [s for _, n, s in cl.squeue() if n == f"demlab-{cid}-1"]
        check(sj and sj[0].startswith("CANCELLED"), f"and in Slurm ({sj})")
        # A cancelled job resumes from nothing: its partial payload and checkpoint go (the
        # threads executor's rule); they were left on the shared file system before.
        left = [p for p in (os.path.join(sdata, "payloads", f"{cid}.h5.partial"),
                            os.path.join(sdata, "checkpoints", f"{cid}.ckpt"))
                if os.path.exists(p)]
        check(not left, f"the cancelled job's partial payload and checkpoint are removed ({left})")

        # --- 5: node death during a job
        (nid,) = d.submit(nodefail)
        ckpt = os.path.join(sdata, "checkpoints", f"{nid}.ckpt")
        prog = os.path.join(sdata, "slurm", nid, "progress-1.json")

        def checkpointed():
            try:
                return os.path.exists(ckpt) and json.load(open(prog))["fraction"] >= 0.15
            except (OSError, ValueError, KeyError):
                return False

        wait_for("a checkpoint of the node-failure job", checkpointed, 60, 0.02)
        spec_path = os.path.join(sdata, "slurm", nid, "spec.json")
        sid = [i for i, n, _ in cl.squeue() if n == f"demlab-{nid}-1"][0]
        cl.kill_slurmd()
        procs = {}  # pid -> (ppid, cmdline)
        for p in os.listdir("/proc"):
            if not p.isdigit():
                continue
            try:
                cmd = open(f"/proc/{p}/cmdline", "rb").read().replace(b"\0", b" ").decode()
                ppid = int(open(f"/proc/{p}/stat").read().rsplit(")", 1)[1].split()[1])
            except (OSError, ValueError, IndexError):
                continue
            procs[int(p)] = (ppid, cmd)
        # The job's slurmstepd, everything below it (batch script, demlab run), and the run
        # itself by its spec path: what dies with a node.
        victims = {p for p, (_, c) in procs.items()
                   if c.startswith(f"slurmstepd: [{sid}.") or spec_path in c}
        grew = True
        while grew:
            more = {p for p, (pp, _) in procs.items() if pp in victims} - victims
            grew = bool(more)
            victims |= more
        # Freeze the run outside a payload flush first: killed inside one, the partial file may
        # be torn and the runner (rightly) starts again instead of resuming, which would make
        # this check of resume depend on timing.
        runs = [p for p in victims if spec_path in procs[p][1]]
        marker = os.path.join(sdata, "payloads", f"{nid}.h5.partial.flushing")

        def stopped(pid):
            # kill(SIGSTOP) returns before the signal is delivered: a thread still running on the
            # other core could open a flush after the marker check. Stopped means every thread
            # of the process is in state T.
            try:
                tasks = os.listdir(f"/proc/{pid}/task")
                return all(open(f"/proc/{pid}/task/{t}/stat").read().rsplit(")", 1)[1].split()[0]
                           in ("T", "t") for t in tasks)
            except (OSError, IndexError):
                return True  # gone: nothing left to write
        for _ in range(500):
            for p in runs:
                os.kill(p, signal.SIGSTOP)
            for _ in range(1000):
                if all(stopped(p) for p in runs):
                    break
                time.sleep(0.001)
            if not os.path.exists(marker):
                break
            for p in runs:
                os.kill(p, signal.SIGCONT)
            time.sleep(0.005)
        for p in victims:
            try:
                os.kill(p, signal.SIGKILL)
            except OSError:
                pass
        log(f"node died: slurmd and {len(victims)} job processes killed (Slurm job {sid})")
        j = wait_for("demlabd to report the node failure", lambda: (
            lambda j: j["attempts"] >= 2 or j["state"] == "failed")(d.job(nid)), 60, 0.25)
        ev = d.events(nid)
        check("demlab.system.010" in ev, "demlabd reported the lost attempt (demlab.system.010)")
        sj = [s for i, _, s in cl.squeue() if i == sid]
        check(sj and sj[0] in ("NODE_FAIL", "FAILED"), f"Slurm ended attempt 1: {sj}")
        cl.start_daemon("slurmd")  # the node comes back (ReturnToService=2)
        j = d.wait_state(nid, ("succeeded", "failed", "cancelled"), 60)
        check(j["state"] == "succeeded" and j["attempts"] == 2,
              f"resubmitted and finished (attempts {j['attempts']})")
        st, res = d.http("GET", f"/v1/results/{nid}")
        out2 = open(os.path.join(sdata, "slurm", nid, "attempt-2.out"), errors="replace").read()
        check(st == 200 and res["summary"].get("resumed") is True,
              "attempt 2 resumed from the checkpoint" +
              ("" if res["summary"].get("resumed") else f"; its output: {out2[-600:]}"))

        # --- payloads equal the threads executor's
        for jid in base_ids:
            threads.wait_state(jid, ("succeeded",), 60)
        by_hash = {threads.job(j)["spec_hash"]: j for j in base_ids}
        for jid in ids + [nid]:
            h = d.job(jid)["spec_hash"]
            a_ds = datasets(os.path.join(sdata, "payloads", f"{jid}.h5"))
            b_ds = datasets(os.path.join(root, "threads", "payloads", f"{by_hash[h]}.h5"))
            check(a_ds.keys() == b_ds.keys() and all(a_ds[k] == b_ds[k] for k in a_ds),
                  f"{jid}: {len(a_ds)} datasets equal the threads executor's byte for byte")
        threads.kill(signal.SIGTERM)
        d.kill(signal.SIGTERM)
        ok = True
    except Failure as e:
        print(f"FAIL: {e}", flush=True)
    except Exception as e:  # a crash of the driver is a failure too, with its context
        import traceback
        traceback.print_exc()
        print(f"FAIL: {e!r}", flush=True)
    finally:
        if not ok:
            for name in ("slurm-a.log", "slurm-b.log", "slurm-c.log", "threads.log"):
                p = os.path.join(root, name)
                if os.path.exists(p):
                    print(f"--- {name} (tail)")
                    print("".join(open(p, errors="replace").readlines()[-25:]))
            p = os.path.join(cl.sl, "log", "slurmctld.log")
            if os.path.exists(p):
                print("--- slurmctld.log (tail)")
                print("".join(open(p, errors="replace").readlines()[-15:]))
        try:
            cl.stop()
        finally:
            cleanup()
        if ok or not os.environ.get("DEMLAB_KEEP_TMP"):
            shutil.rmtree(root, ignore_errors=True)
        else:
            print(f"kept {root}")
    log("passed" if ok else "failed")
    return 0 if ok else 1


if __name__ == "__main__":
    atexit.register(cleanup)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))
    sys.exit(main())
