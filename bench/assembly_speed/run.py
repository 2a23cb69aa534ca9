#!/usr/bin/python3
"""The generator's wall time on two builds side by side, and proof that both make the same packing.

For each seed and each repeat it runs build/bench/assembly_probe of every build in turn (A, B, A,
B, ...: the machine's noise falls on both alike), and prints per seed the steps, whether the
builds' packings are equal (the FNV-1a digest of the whole saved state that assembly_probe
prints), and the median wall time and ns per particle-step of each build; then the median and
the largest wall time over the seeds, and how many seeds finish within --target seconds.

Usage (from the repository root; the second build is e.g. a worktree of the commit before):

  /usr/bin/python3 bench/assembly_speed/run.py --builds /tmp/base/build build \\
      --particles 1000 --seeds $(seq 1 16) --repeats 3
  /usr/bin/python3 bench/assembly_speed/run.py --builds build --particles 10020 --seeds 1 2 3 4 5 \\
      --repeats 1 --target 30

Every run is pinned to one CPU (--cpu; the default is the highest this process may use): on a
virtual machine the cores need not be equally fast.
"""
import argparse
import os
import re
import statistics
import subprocess
import sys


def probe(build, particles, seed, relaxation, cpu):
    exe = os.path.join(build, "bench", "assembly_probe")
    env = dict(os.environ, DEMLAB_RELAXATION=relaxation)
    out = subprocess.run([exe, str(particles), str(seed), "1"], env=env, check=True,
                         capture_output=True, text=True,
                         preexec_fn=lambda: os.sched_setaffinity(0, {cpu})).stdout
    steps = re.search(r"^steps (\d+)\s+wall ([\d.]+) s\s+\(([\d.]+) ns", out, re.M)
    digest = re.search(r"^state digest ([0-9a-f]+)", out, re.M)
    e = re.search(r"\be ([\d.]+)", out)
    return {"steps": int(steps.group(1)), "wall": float(steps.group(2)),
            "ns": float(steps.group(3)), "digest": digest.group(1), "e": float(e.group(1))}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--builds", nargs="+", default=["build"], help="build directories")
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--seeds", type=int, nargs="+", default=list(range(1, 17)))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--relaxation", choices=["fire", "local_damping"], default="fire")
    ap.add_argument("--target", type=float, default=1.0, help="seconds a packing may take")
    # The two vCPUs of this VM need not be equally fast (2026-12-25: the same run took 29 ns per
    # particle-step on cpu 0 and 23.5 on cpu 1), so every run is pinned to one.
    ap.add_argument("--cpu", type=int, default=max(os.sched_getaffinity(0)),
                    help="the CPU every run is pinned to (default: the highest allowed)")
    a = ap.parse_args()
    print("# command: /usr/bin/python3 bench/assembly_speed/run.py " + " ".join(sys.argv[1:]))
    names = [os.path.normpath(b) for b in a.builds]
    print("# builds: " + ", ".join(f"{chr(65 + k)} = {n}" for k, n in enumerate(names)) +
          f"; every run pinned to cpu {a.cpu}")
    head = f"{'seed':>4} {'steps':>8} {'e':>7} {'same':>5}"
    for k in range(len(names)):
        head += f" {'wall ' + chr(65 + k):>8} {'ns ' + chr(65 + k):>7}"
    if len(names) == 2:
        head += f" {'B/A':>6}"
    print(head)
    walls = [[] for _ in names]
    for seed in a.seeds:
        runs = [[] for _ in names]
        for _ in range(a.repeats):
            for k, b in enumerate(names):
                runs[k].append(probe(b, a.particles, seed, a.relaxation, a.cpu))
        first = runs[0][0]
        same = all(r["digest"] == first["digest"] and r["steps"] == first["steps"]
                   for rs in runs for r in rs)
        line = f"{seed:>4} {first['steps']:>8} {first['e']:>7.4f} {'yes' if same else 'NO':>5}"
        med = []
        for k in range(len(names)):
            w = statistics.median(r["wall"] for r in runs[k])
            ns = statistics.median(r["ns"] for r in runs[k])
            walls[k].append(w)
            med.append(w)
            line += f" {w:>8.2f} {ns:>7.1f}"
        if len(names) == 2:
            line += f" {med[1] / med[0]:>6.3f}"
        print(line, flush=True)
    for k, n in enumerate(names):
        w = walls[k]
        within = sum(1 for x in w if x <= a.target)
        print(f"# {chr(65 + k)} {n}: median {statistics.median(w):.2f} s, largest {max(w):.2f} s, "
              f"{within} of {len(w)} seeds within {a.target:g} s")


if __name__ == "__main__":
    main()
