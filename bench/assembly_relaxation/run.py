#!/usr/bin/python3
"""The generator's two relaxations side by side: FIRE (the default) and local damping.

For each seed it makes one packing with each (build/bench/assembly_probe: the time, the steps and
the packing's statistics) and shears it in Series I (build/bench/run_probe, the σ21–γ curve), then
prints the seed-by-seed table, the mean ± sd of every quantity for each relaxation, and whether
the means differ by more than their seed-to-seed spread allows (|Δ mean| > 2 × standard error of
the difference). Usage (from the repository root, after scripts/build release):

  /usr/bin/python3 bench/assembly_relaxation/run.py --particles 1000 --seeds 1 2 3 4 5 6 7 8
  /usr/bin/python3 bench/assembly_relaxation/run.py --particles 10020 --seeds 1 2 3 --relaxations fire --no-shear
  /usr/bin/python3 bench/assembly_relaxation/run.py --particles 400 --seeds 7 8 9 --rate-check
  /usr/bin/python3 bench/assembly_relaxation/run.py --particles 400 --seeds $(seq 1 30) --rate-check --jobs 2

--rate-check instead shears every packing at inertial numbers 1e-4 and 5e-5 and prints, for each
relaxation, the largest |Δσ21| between the two rates' seed-mean curves on the hardening branch
(up to 95 % of the peak), as a fraction of the peak: the rate-convergence test's statistic. With
six seeds or more it also prints that statistic on consecutive triples of seeds (the test's
sample) and on each seed alone (mean ± standard error), the spread the test's bound sits in.
"""
import argparse
import concurrent.futures
import json
import math
import os
import re
import statistics
import subprocess
import sys
import tempfile

import h5py
import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROBE = os.path.join(ROOT, "build", "bench", "assembly_probe")
RUN = os.path.join(ROOT, "build", "bench", "run_probe")
# Small packings scatter in e: the tests use 0.18 (tests/support/test_assembly.hpp).
TARGET_E = {False: 0.172, True: 0.18}
GAMMAS = (0.0025, 0.005, 0.01, 0.02, 0.03)


def generate(particles, seed, relaxation):
    env = dict(os.environ, DEMLAB_RELAXATION=relaxation)
    out = subprocess.run([PROBE, str(particles), str(seed), "1"], env=env, check=True,
                         capture_output=True, text=True).stdout
    num = r"([-+0-9.e]+)"
    pick = lambda pattern: float(re.search(pattern, out, re.M).group(1))
    return {
        "e": pick(r"\be " + num),
        "z": pick(r"\bz " + num),
        "z_nr": pick(r"z_nr " + num),
        "rattlers": pick(r"rattlers " + num),
        "overlap": pick(r"mean overlap " + num),
        "fabric": pick(r"fabric anisotropy " + num),
        "steps": pick(r"^steps " + num),
        "wall_s": pick(r"wall " + num),
    }


def sigma21_curve(particles, seed, relaxation, gamma_max, workdir, inertial=1e-4):
    spec = {"schema_version": 1, "series": "I", "seed": seed,
            "assembly": {"generate": {"particles": particles, "relaxation": relaxation,
                                          "target_void_ratio": TARGET_E[particles <= 400]}},
            "loading": {"gamma_max": gamma_max, "rate": {"inertial_number": inertial}},
            "outputs": {"timeseries_interval": 0.00025}, "numerics": {"threads": 1}}
    path = os.path.join(workdir, "spec.json")
    with open(path, "w") as f:
        json.dump(spec, f)
    payload = os.path.join(workdir, f"s{seed}_{relaxation}.h5")
    subprocess.run([RUN, path, payload], check=True, capture_output=True)
    with h5py.File(payload, "r") as f:
        g = np.asarray(f["/timeseries/gamma"])
        s = np.asarray(f["/timeseries/sigma21"])
    os.remove(payload)
    return g, s


def shear(particles, seed, relaxation, gamma_max, workdir):
    g, s = sigma21_curve(particles, seed, relaxation, gamma_max, workdir)
    row = {f"σ21@{x:g}": float(np.interp(x, g, s)) for x in GAMMAS if x <= gamma_max}
    row["peak σ21"] = float(s.max())
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    ap.add_argument("--relaxations", nargs="+", default=["fire", "local_damping"])
    ap.add_argument("--gamma-max", type=float, default=0.03)
    ap.add_argument("--no-shear", action="store_true")
    ap.add_argument("--rate-check", action="store_true")
    ap.add_argument("--jobs", type=int, default=1, help="--rate-check: runs at a time")
    a = ap.parse_args()
    print("command: /usr/bin/python3 bench/assembly_relaxation/run.py " + " ".join(sys.argv[1:]))
    if a.rate_check:
        return rate_check(a)
    rows = {r: [] for r in a.relaxations}
    with tempfile.TemporaryDirectory() as work:
        for seed in a.seeds:
            for r in a.relaxations:
                row = generate(a.particles, seed, r)
                if not a.no_shear:
                    row.update(shear(a.particles, seed, r, a.gamma_max, work))
                rows[r].append(row)
                print(f"seed {seed:3d} {r:14s} " +
                      "  ".join(f"{k} {v:.4g}" for k, v in row.items()), flush=True)
    keys = list(rows[a.relaxations[0]][0].keys())
    print(f"\n{a.particles} disks, seeds {a.seeds}: mean ± sd over seeds")
    print(f"{'quantity':12s} " + " ".join(f"{r:>22s}" for r in a.relaxations) +
          ("   |Δ|/SE   verdict" if len(a.relaxations) == 2 else ""))
    for k in keys:
        cols, stats = [], []
        for r in a.relaxations:
            v = [row[k] for row in rows[r]]
            m, sd = statistics.fmean(v), (statistics.stdev(v) if len(v) > 1 else 0.0)
            stats.append((m, sd, len(v)))
            cols.append(f"{m:12.5g} ± {sd:<8.3g}")
        line = f"{k:12s} " + " ".join(f"{c:>22s}" for c in cols)
        if len(stats) == 2 and k not in ("steps", "wall_s"):
            (m1, s1, n1), (m2, s2, n2) = stats
            se = math.sqrt(s1 * s1 / n1 + s2 * s2 / n2)
            z = abs(m1 - m2) / se if se > 0 else float("inf")
            line += f"   {z:6.2f}   {'same' if z <= 2 else 'DIFFERENT'}"
        print(line)
    if len(a.relaxations) == 2:
        t = [statistics.median(row["wall_s"] for row in rows[r]) for r in a.relaxations]
        print(f"median generation wall: {a.relaxations[0]} {t[0]:.2f} s, "
              f"{a.relaxations[1]} {t[1]:.2f} s ({t[1] / t[0]:.1f}x)")


def hardening_gap(fast, slow):
    """The rate-convergence test's statistic for one pair of curves (seed means or one seed's):
    the largest |fast - slow| up to where `slow` first reaches 95 % of its peak, over the peak."""
    peak = slow.max()
    end = int(np.argmax(slow >= 0.95 * peak))
    return np.abs(fast - slow)[: end + 1].max() / peak, peak, end


def rate_check(a):
    grid = np.arange(5e-4, 0.02 + 1e-12, 5e-4)
    jobs = [(r, inertial, seed) for r in a.relaxations for inertial in (1e-4, 5e-5)
            for seed in a.seeds]
    with tempfile.TemporaryDirectory() as work, \
            concurrent.futures.ThreadPoolExecutor(max_workers=a.jobs) as pool:
        def one(job):
            r, inertial, seed = job
            sub = os.path.join(work, f"{r}_{inertial:g}_{seed}")
            os.makedirs(sub)
            g, s = sigma21_curve(a.particles, seed, r, 0.02, sub, inertial)
            return np.interp(grid, g, s)
        curves = dict(zip(jobs, pool.map(one, jobs)))
    for r in a.relaxations:
        fast = [curves[(r, 1e-4, seed)] for seed in a.seeds]
        slow = [curves[(r, 5e-5, seed)] for seed in a.seeds]
        worst, peak, end = hardening_gap(np.mean(fast, axis=0), np.mean(slow, axis=0))
        print(f"{r:14s} peak σ21 {peak:.4f}  hardening branch to γ {grid[end]:.4f}  "
              f"max |σ21(I 1e-4) - σ21(I 5e-5)| = {100 * worst:.2f} % of the peak", flush=True)
        if len(a.seeds) < 6:
            continue
        # The same statistic on consecutive triples of seeds (the test's sample size), and on
        # each seed alone: how often three seeds pass the test's 1 %, and the spread behind it.
        triples = [hardening_gap(np.mean(fast[k:k + 3], axis=0), np.mean(slow[k:k + 3], axis=0))[0]
                   for k in range(0, len(a.seeds) - 2, 3)]
        single = [hardening_gap(f, s)[0] for f, s in zip(fast, slow)]
        se = statistics.stdev(single) / math.sqrt(len(single))
        print(f"{r:14s} triples of seeds: {100 * statistics.fmean(triples):.2f} % mean, "
              f"{100 * max(triples):.2f} % largest, {sum(t >= 0.01 for t in triples)} of "
              f"{len(triples)} at or above 1 % [" + " ".join(f"{100 * t:.2f}" for t in triples) +
              f"]; one seed: {100 * statistics.fmean(single):.2f} ± {100 * se:.2f} % (mean ± SE)",
              flush=True)


if __name__ == "__main__":
    main()
