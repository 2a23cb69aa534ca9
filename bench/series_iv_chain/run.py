#!/usr/bin/python3
"""Series IV's uniform stage run once per packing instead of once per gamma_o, measured.

For one packing, the stage owners of `demlab reproduce --scale full` (condition 1+, n = 8,
phi = -1.309, I = 3e-5, the seven gamma_o 0.005 ... 0.05; src/reproduce/plan.cpp) run two ways
side by side, one process each:
  scratch  each gamma_o in its own cache holding only the packing: every owner runs its uniform
           stage from zero (what the campaign did before the stages were shared);
  chained  one cache, gamma_o ascending: each owner continues the stage from the point the one
           before it stored (what `demlab reproduce` does now).
Prints, per gamma_o, each way's wall time and steps, the totals and their ratio, and checks that
the two payloads of each gamma_o are equal dataset by dataset, bit for bit.

  /usr/bin/python3 bench/series_iv_chain/run.py [--particles 10020] [--seed 1]
      [--packings DIR] [--out DIR] [--demlab build/client/demlab]

--packings: a cache to copy the packing from (a campaign's OUT/assembly-cache); without it the
packing is generated once first (local damping, as the campaign's: minutes at 10,020 disks).
"""
import argparse
import glob
import json
import os
import shutil
import subprocess
import sys
import threading

import h5py
import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
GAMMA_O = [0.005, 0.01, 0.015, 0.02, 0.03, 0.04, 0.05]


def spec_for(particles, seed, gamma_o):
    # The campaign's Series IV owner (plan.cpp, scale.cpp at --scale full).
    return {
        "schema_version": 1,
        "series": "IV",
        "seed": seed,
        "assembly": {"generate": {"particles": particles, "relaxation": "local_damping",
                                  "sizes": "paper_cell_height"}},
        "loading": {"n": 8, "phi": -1.3089969389957472, "gamma_o": gamma_o, "condition": 1,
                    "increment": {"size": 0.001, "sign": 1},
                    "rate": {"inertial_number": 3e-5}},
        "outputs": {"slices": 96, "profile_interval": 0.1, "timeseries_interval": 0.005,
                    "body_forces": True},
    }


def run(demlab, spec, payload, cache):
    path = payload + ".json"
    with open(path, "w") as f:
        json.dump(spec, f)
    result = payload + ".result.json"
    p = subprocess.run([demlab, "run", path, "-o", payload, "--assembly-cache", cache,
                        "--no-resume", "--result-file", result], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"demlab run failed for {path}:\n{p.stderr[-2000:]}")
    with open(result) as f:
        out = json.load(f)
    return out.get("summary", out)


def datasets(path):
    out = {}
    with h5py.File(path) as h:
        h.visititems(lambda name, obj: out.__setitem__(name, np.asarray(obj[()]))
                     if isinstance(obj, h5py.Dataset) else None)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=10020)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--packings", default="")
    ap.add_argument("--out", default="/tmp/series_iv_chain")
    ap.add_argument("--demlab", default=os.path.join(ROOT, "build", "client", "demlab"))
    args = ap.parse_args()
    print("# " + " ".join(["/usr/bin/python3", "bench/series_iv_chain/run.py"] + sys.argv[1:]))
    shutil.rmtree(args.out, ignore_errors=True)
    seed_cache = os.path.join(args.out, "packing")
    os.makedirs(seed_cache)
    if args.packings:
        for f in glob.glob(os.path.join(args.packings, "*.h5")) + \
                glob.glob(os.path.join(args.packings, "*.json")):
            name = os.path.basename(f)
            if len(name.split(".")[0]) == 64:  # packings only, no prefixes or points
                shutil.copy(f, seed_cache)
    # Makes the packing if it is not there (a Series II job to the first output).
    probe = spec_for(args.particles, args.seed, GAMMA_O[0])
    probe["series"] = "II"
    probe["loading"] = {"gamma_max": 1e-4}
    probe["outputs"] = {"slices": 96}
    made = run(args.demlab, probe, os.path.join(args.out, "packing.h5"), seed_cache)
    print(f"# packing {made['assembly_id'][:16]}: {made['time_breakdown_s']['assembly']:.1f} s "
          f"to make or load")

    rows = {"scratch": [], "chained": []}
    chained_cache = os.path.join(args.out, "chained-cache")
    shutil.copytree(seed_cache, chained_cache)

    def scratch():
        for g in GAMMA_O:
            cache = os.path.join(args.out, f"scratch-cache-{g}")
            shutil.copytree(seed_cache, cache)
            payload = os.path.join(args.out, f"scratch-{g}.h5")
            rows["scratch"].append((g, payload, run(args.demlab, spec_for(args.particles,
                                                                           args.seed, g),
                                                    payload, cache)))
            shutil.rmtree(cache)

    def chained():
        for g in GAMMA_O:
            payload = os.path.join(args.out, f"chained-{g}.h5")
            rows["chained"].append((g, payload, run(args.demlab, spec_for(args.particles,
                                                                           args.seed, g),
                                                    payload, chained_cache)))

    threads = [threading.Thread(target=scratch), threading.Thread(target=chained)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()

    print(f"{'gamma_o':>8} {'scratch s':>10} {'steps':>9} {'chained s':>10} {'steps':>9} "
          f"{'reused':>9}  datasets equal")
    tot = {"scratch": [0.0, 0], "chained": [0.0, 0]}
    all_equal = True
    for (g, pa, sa), (_, pb, sb) in zip(rows["scratch"], rows["chained"]):
        a, b = datasets(pa), datasets(pb)
        equal = sorted(a) == sorted(b) and all(
            a[k].shape == b[k].shape and a[k].tobytes() == b[k].tobytes() for k in a)
        all_equal &= equal
        for key, s in (("scratch", sa), ("chained", sb)):
            tot[key][0] += s["wall_time_s"]
            tot[key][1] += s["steps_this_attempt"]
        print(f"{g:8.3f} {sa['wall_time_s']:10.1f} {sa['steps_this_attempt']:9d} "
              f"{sb['wall_time_s']:10.1f} {sb['steps_this_attempt']:9d} "
              f"{sb['series_iv_uniform_stage_steps_reused']:9d}  "
              f"{'yes' if equal else 'NO'} ({len(a)})")
    print(f"{'total':>8} {tot['scratch'][0]:10.1f} {tot['scratch'][1]:9d} "
          f"{tot['chained'][0]:10.1f} {tot['chained'][1]:9d}")
    print(f"# chained / scratch: wall {tot['chained'][0] / tot['scratch'][0]:.3f}, steps "
          f"{tot['chained'][1] / tot['scratch'][1]:.3f}; every payload equal: "
          f"{'yes' if all_equal else 'NO'}")
    return 0 if all_equal else 1


if __name__ == "__main__":
    sys.exit(main())
