#!/usr/bin/python3
"""Incremental moduli against the numerics: Series IV's G^ep,+/- (condition 1) and B2^ep,+/-
(condition 3), read as the reproduction reads them (holds subtracted where the reading levels stop
straining, condition 3; condition 1 as measured), at a ladder of settings, against the slowest, finest run,
over several packings; and the same moduli read without any hold.

  /usr/bin/python3 bench/speed_vs_error/series_iv_rates.py [--particles 2000] [--gamma-o 0.01]
      [--seeds 1 2 3 4] [--settings 'default,I=3e-05,former default, I=3e-05']
      [--reference finest|I=1e-05] [--jobs 2]

Each packing runs, per setting, condition 1 with both signs and its hold, and condition 3 with
both signs and its hold (n = 4, the increments sized as bench/constraint/series_iv_hold.sh and
the reproduction: a peak strain of ~1e-3). `demlab analyze table2` reads each packing's six
payloads into one Table 2 row, as the reproduction does. A setting's error is, per packing, its
modulus minus the reference's (--reference: by default 'finest', I = 1e-5 with time-step
fraction 0.05 and local damping 0.1 as bench/speed_vs_error/run.py, ~70 s of CPU for its uniform
stage to 1 % at 2,000 disks; 'I=1e-05' is the default numerics at that rate, six times
cheaper); the table gives their mean and standard error over the packings, the mean
|difference|, and the CPU time of the six runs (user + sys of the children). The
reference's own spread over the packings is printed beside it: it is the sampling noise that a
campaign averages over, against which a setting's difference is small or not. A second table
reads the same runs without their holds: where a modulus is closer to rate independent with its
hold subtracted than without, the hold removes a relaxation that the increment also undergoes.
"""
import argparse
import csv
import io
import os
import re
import subprocess
import sys

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)
from run import DEFAULT, FORMER_DEFAULT, REFERENCE_SETTING, name, run_all  # noqa: E402

SETTINGS = {name(s): s for s in [{}, {"I": 1e-5}, {"I": 3e-5}, {"I": 1e-3}, {"I": 3e-4},
                                  FORMER_DEFAULT, dict(FORMER_DEFAULT, I=3e-5)]}
SETTINGS["finest"] = REFERENCE_SETTING  # run.py's reference: I = 1e-5, fraction 0.05, damping 0.1
# condition -> increment size (each runs with both signs and as a hold): a peak strain of ~1e-3
# at n = 4 on 2,000 disks, as condition 3 of bench/constraint/series_iv_hold.sh
RUNS = {1: 1e-3, 3: 1e-4}
MODULI = ("G_plus", "G_minus", "B2_plus", "B2_minus")


def spec_for(particles, gamma_o, setting, seed, condition, run):
    s = dict(DEFAULT, **setting)
    increment = {"size": RUNS[condition]}
    if run == "hold":
        increment["hold"] = True
    else:
        increment["sign"] = 1 if run == "plus" else -1
    return {
        "schema_version": 1,
        "label": f"series_iv_rates {name(setting)} c{condition} {run}",
        "series": "IV",
        "seed": seed,
        "assembly": {"generate": {"particles": particles,
                                  "relaxation": "local_damping"}},  # its results' packings
        "loading": {"n": 4, "gamma_o": gamma_o, "condition": condition, "increment": increment,
                    "rate": {"inertial_number": s["I"]}},
        "outputs": {"profile_interval": 0.05, "timeseries_interval": 0.001, "slices": 48},
        "numerics": {"threads": 1, "time_step_fraction": s["fraction"],
                     "local_damping": s["damping"]},
    }


def table2(demlab, files):
    """The one Table 2 row of one packing's payloads, as floats (NaN where empty)."""
    p = subprocess.run([demlab, "analyze", "table2", *files], capture_output=True, text=True)
    if p.returncode != 0:
        sys.exit(f"demlab analyze table2 failed:\n{p.stderr[-2000:]}")
    rows = list(csv.DictReader(io.StringIO(p.stdout)))  # the summary line goes to stderr
    if len(rows) != 1:
        sys.exit(f"expected one Table 2 row, got {len(rows)}:\n{p.stdout}")
    return {k: float(rows[0][k]) if rows[0][k] else float("nan") for k in MODULI}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--gamma-o", type=float, default=0.01)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4])
    ap.add_argument("--settings", default="default,I=3e-05,former default, I=3e-05")
    ap.add_argument("--reference", default="finest",
                    help="the setting the others are compared with: 'finest' (run.py's "
                         "reference; a uniform stage to 1 %% at 2,000 disks takes ~70 s of CPU) "
                         "or a ladder name")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--probe", default=os.path.join(ROOT, "build", "bench", "run_probe"))
    ap.add_argument("--demlab", default=os.path.join(ROOT, "build", "client", "demlab"))
    ap.add_argument("--out", default="build/series_iv_rates")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    print(f"# command: /usr/bin/python3 bench/speed_vs_error/series_iv_rates.py --particles "
          f"{a.particles} --gamma-o {a.gamma_o} --seeds {' '.join(map(str, a.seeds))} "
          f"--settings '{a.settings}' --reference '{a.reference}' --jobs {a.jobs}")
    wanted = re.split(r",(?! )", a.settings)
    unknown = [w for w in wanted + [a.reference] if w not in SETTINGS]
    if unknown:
        sys.exit(f"--settings: unknown {unknown} (known: {', '.join(SETTINGS)})")
    settings = {"reference": SETTINGS[a.reference]} | {w: SETTINGS[w] for w in wanted}
    files, tasks = {}, []
    for label, setting in settings.items():
        for seed in a.seeds:
            for condition in RUNS:
                for run in ("plus", "minus", "hold"):
                    out = os.path.join(a.out, f"{label.replace(' ', '_').replace(',', '')}"
                                              f"_s{seed}_c{condition}_{run}.h5")
                    files.setdefault((label, seed), []).append(out)
                    tasks.append((spec_for(a.particles, a.gamma_o, setting, seed, condition,
                                           run), out))
    results = run_all(a.probe, tasks, a.out, a.jobs)
    cpu = {k: sum(results[f][2] for f in v) for k, v in files.items()}
    rows = {k: table2(a.demlab, v) for k, v in files.items()}
    raw = {k: table2(a.demlab, [f for f in v if not f.endswith("_hold.h5")])
           for k, v in files.items()}
    se = lambda v: float(np.std(v, ddof=1) / np.sqrt(len(v))) if len(v) > 1 else float("nan")
    sd = lambda v: float(np.std(v, ddof=1)) if len(v) > 1 else float("nan")
    for seed in a.seeds:
        print(f"#   seed {seed:>2}: " + "; ".join(
            f"{label} " + ", ".join(f"{m} {rows[(label, seed)][m]:.1f}" for m in MODULI)
            for label in settings))
    for title, table in (("as the reproduction reads them", rows), ("without holds", raw)):
        ref = {m: np.array([table[("reference", s)][m] for s in a.seeds]) for m in MODULI}
        print(f"{a.particles} disks, gamma_o {a.gamma_o}, n = 4, {len(a.seeds)} packings, "
              f"reference '{a.reference}', moduli {title}. G in p0, B2 in D50^2 p0; each "
              f"setting: mean difference from the reference +- standard error, "
              f"[mean |difference|]")
        print(f"{'setting':>24} {'CPU s':>7} " + " ".join(f"{m:>24}" for m in MODULI))
        print(f"{'reference: mean, sd':>24} "
              f"{np.mean([cpu[('reference', s)] for s in a.seeds]):>7.1f} "
              + " ".join(f"{ref[m].mean():>8.1f}, sd {sd(ref[m]):.1f}".rjust(24)
                         for m in MODULI))
        for label in wanted:
            d = {m: np.array([table[(label, s)][m] for s in a.seeds]) - ref[m] for m in MODULI}
            print(f"{label:>24} {np.mean([cpu[(label, s)] for s in a.seeds]):>7.1f} " + " ".join(
                f"{d[m].mean():>+8.1f} +- {se(d[m]):<5.1f} [{np.mean(np.abs(d[m])):.1f}]"
                .rjust(24) for m in MODULI))
    return 0


if __name__ == "__main__":
    sys.exit(main())
