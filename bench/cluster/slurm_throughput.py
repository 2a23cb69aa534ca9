#!/usr/bin/python3
"""How many jobs per hour one demlabd can feed to Slurm (docs/cluster.md).

Starts the same private single-node Slurm as tests/cluster (root needed), a demlabd with
`--executor slurm`, submits a campaign of N tiny jobs (32 disks, a few thousand steps, one shared
cached packing) and reports:
  - end to end: N jobs from POST to all succeeded, as jobs/hour on this node;
  - the daemon's cost per submission (claim + files + sbatch), from its job.submitted log lines;
  - sbatch and squeue latencies measured directly, and N `sbatch --wrap true` jobs alone (what
    the cluster itself takes for the same count);
  - demlabd's CPU time per job (poll, progress, result, SHA-256).
Usage: sudo bench/cluster/slurm_throughput.py --demlabd build/server/demlabd \
           --demlab build/client/demlab [--jobs 60] [--poll-ms 1000]
"""
import argparse
import json
import os
import shutil
import statistics
import sys
import tempfile
import time

here = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(here, "..", "..", "tests", "cluster"))
from slurm_local import Cluster, Demlabd, cleanup, run, tiny_spec, wait_for  # noqa: E402
import slurm_local  # noqa: E402

slurm_local.DEADLINE = float("inf")  # the test's 170 s budget does not apply here


def cpu_seconds(pid):
    f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
    return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")


def timed(argv, env, n):
    t = []
    for _ in range(n):
        t0 = time.monotonic()
        run(argv, env=env)
        t.append(time.monotonic() - t0)
    return statistics.median(t)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--demlabd", required=True)
    ap.add_argument("--demlab", required=True)
    ap.add_argument("--jobs", type=int, default=60)
    ap.add_argument("--poll-ms", type=int, default=1000)
    a = ap.parse_args()
    a.demlabd, a.demlab = os.path.abspath(a.demlabd), os.path.abspath(a.demlab)
    root = tempfile.mkdtemp(prefix="demlab-cluster-bench-")
    cl = Cluster(root)
    try:
        cl.start()
        cache = os.path.join(root, "assemblies")
        base = tiny_spec(0.002)
        spec = os.path.join(root, "warm.json")
        json.dump(base, open(spec, "w"))
        t0 = time.monotonic()
        run([a.demlab, "run", spec, "-o", os.path.join(root, "warm.h5"), "--assembly-cache",
             cache], timeout=120)
        one_job_s = time.monotonic() - t0
        t0 = time.monotonic()
        run([a.demlab, "run", spec, "-o", os.path.join(root, "warm2.h5"), "--assembly-cache",
             cache], timeout=120)
        one_job_s = time.monotonic() - t0  # the second run: packing from the cache
        wait_for("the node", lambda: cl.sinfo_state() == "idle", 20, 0.2)
        sbatch_s = timed(["sbatch", "--parsable", "-o", "/dev/null", "--wrap", "true"],
                         cl.env, 10)
        d = Demlabd(a.demlabd, os.path.join(root, "data"),
                    ["--assembly-cache", cache, "--executor", "slurm", "--slurm-poll-ms",
                     str(a.poll_ms), "--slurm-demlab", a.demlab], cl.env, "bench")
        cpu0 = cpu_seconds(d.p.pid)
        gammas = [round(0.002 + 1e-5 * i, 6) for i in range(a.jobs)]
        campaign = {"schema_version": 1,
                    "campaign": {"name": "bench", "base": base, "mode": "product",
                                 "sweep": {"loading.gamma_max": gammas}}}
        t0 = time.monotonic()
        ids = d.submit(campaign)
        for jid in ids:
            wait_for(jid, lambda: d.job(jid)["state"] in ("succeeded", "failed"), 600, 0.2)
        wall = time.monotonic() - t0
        cpu = cpu_seconds(d.p.pid) - cpu0
        failed = [j for j in ids if d.job(j)["state"] != "succeeded"]
        squeue_s = timed(["squeue", "--me", "-h", "-t", "all", "-o", "%i|%j|%T|%r"], cl.env,
                         10)
        # Per-submission cost inside demlabd: spacing of job.submitted lines in the first burst.
        stamps = []
        for line in open(os.path.join(root, "bench.log")):
            if '"job.submitted"' in line:
                ts = json.loads(line)["ts"]
                h, m, s = ts[11:23].split(":")
                stamps.append(int(h) * 3600 + int(m) * 60 + float(s))
        gaps = [b - x for x, b in zip(stamps, stamps[1:]) if b - x < 0.5]
        per_submit = statistics.median(gaps) if gaps else float("nan")
        d.kill()
        # Slurm alone, same node, same count: how much of the end-to-end time is the cluster's.
        t0 = time.monotonic()
        raw = [run(["sbatch", "--parsable", "-o", "/dev/null", "--wrap", "true"],
                   env=cl.env).stdout.strip() for _ in range(a.jobs)]
        wait_for("the raw jobs", lambda: all(
            s == "COMPLETED" for i, _, s in cl.squeue() if i in raw), 900, 0.2)
        raw_wall = time.monotonic() - t0
        print(f"jobs                      {a.jobs} ({len(failed)} failed), poll {a.poll_ms} ms")
        print(f"one job alone (demlab run) {one_job_s:.3f} s")
        print(f"end to end                {wall:.1f} s = {a.jobs / wall * 3600:.0f} jobs/hour "
              f"on this 2-CPU node")
        print(f"Slurm alone               {raw_wall:.1f} s for {a.jobs} x sbatch --wrap true "
              f"= {a.jobs / raw_wall * 3600:.0f} jobs/hour")
        print(f"sbatch (direct)           {sbatch_s * 1000:.1f} ms median")
        print(f"squeue -t all, {a.jobs + 10} jobs  {squeue_s * 1000:.1f} ms median")
        print(f"demlabd per submission    {per_submit * 1000:.1f} ms median "
              f"(claim + spec/script files + sbatch) -> "
              f"{3600 / per_submit:.0f} submissions/hour ceiling")
        print(f"demlabd CPU               {cpu:.2f} s for {a.jobs} jobs "
              f"= {cpu / a.jobs * 1000:.1f} ms per job")
        cl.stop()
        return 0 if not failed else 1
    finally:
        cleanup()
        shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    sys.exit(main())
