#!/usr/bin/python3
"""Does the body-force controller's tuning leak into the results? Halve its gains and compare.

The controller's command is a = Kp e + Kd de/dt + Ki integral(e) with Kp = wc^2, Kd = 2 zeta wc and
Ki = (integral wc) wc^2 (docs/physics.md). Halving all three gains means wc / sqrt(2),
zeta / sqrt(2) and integral * sqrt(2). For Series II and Series III (n = 8), this runs the default
and the halved controller on one packing and reports the largest |d sigma21| / p0 over the strain
range, beside a control pair that differs only by a 0.1 % smaller time step: granular dynamics
amplifies any perturbation, so that is the floor below which no setting can be told apart.

With several --seeds (packings), it also reports the systematic part: the mean over the packings
of d sigma21(gamma), whose chaotic scatter averages out, as its largest |mean| over the strain
range with the standard error there.

  /usr/bin/python3 bench/constraint/gain_sensitivity.py [--particles 2000] [--seeds 1 2 3]
      [--gamma-max 0.02] [--out DIR]
"""
import argparse
import math
import os
import sys

import h5py
import numpy as np

from probe_run import run_probe

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
DEFAULT = {"omega_c": 0.5, "zeta": 0.8, "integral": 0.5}  # proto/schemas defaults
HALVED = {"omega_c": 0.5 / math.sqrt(2), "zeta": 0.8 / math.sqrt(2),
          "integral": 0.5 * math.sqrt(2)}


def spec_for(series, args, body_force, fraction=None):
    loading = {"gamma_max": args.gamma_max}
    if series == "III":
        loading.update({"n": 8, "phi": 0.0})
    numerics = {"threads": 1, "body_force": body_force}
    if fraction is not None:
        numerics["time_step_fraction"] = fraction
    return {
        "schema_version": 1,
        "label": f"gain sensitivity, Series {series}",
        "series": series,
        "seed": args.seed,
        "assembly": {"generate": {"particles": args.particles,
                                  "relaxation": "local_damping"}},  # its results' packings
        "loading": loading,
        "outputs": {"slices": 32, "profile_interval": args.gamma_max,
                    "timeseries_interval": 1e-4},
        "numerics": numerics,
    }


def run(probe, spec, out_h5):
    """sigma21 / p0 against the driving measure, sorted by it."""
    run_probe(probe, spec, out_h5)
    with h5py.File(out_h5, "r") as f:
        lam, s21, s22 = (f["timeseries/" + k][:] for k in ("lambda", "sigma21", "sigma22"))
    order = np.argsort(lam, kind="stable")
    return lam[order], s21[order] / -np.mean(s22)


def on_grid(a, b, grid):
    return np.interp(grid, *b) - np.interp(grid, *a)


def max_diff(a, b):
    grid = np.linspace(0.0, min(a[0][-1], b[0][-1]), 400)
    return float(np.max(np.abs(on_grid(a, b, grid))))


def systematic(diffs):
    """Largest |mean over packings| of the differences (rows) and the standard error there."""
    d = np.array(diffs)
    mean = d.mean(axis=0)
    se = d.std(axis=0, ddof=1) / np.sqrt(len(d))
    k = int(np.argmax(np.abs(mean)))
    return mean[k], se[k]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--seeds", type=int, nargs="+", default=[1])
    ap.add_argument("--gamma-max", type=float, default=0.02)
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "gain_sensitivity"))
    ap.add_argument("--probe", default=os.path.join(ROOT, "build", "bench", "run_probe"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    print("# command: /usr/bin/python3 bench/constraint/gain_sensitivity.py " +
          " ".join(sys.argv[1:]))
    print(f"# {args.particles} disks, seeds {' '.join(map(str, args.seeds))}, "
          f"0-{args.gamma_max:g} of the driving strain; max |d sigma21| / p0 against the default "
          "controller")
    print(f"{'series':>6} {'seed':>4} {'peak s21/p0':>11} {'gains halved':>13} "
          f"{'control (dt -0.1%)':>19}")
    grid = np.linspace(0.0, args.gamma_max, 400)
    for series in ("II", "III"):
        halved, control = [], []
        for seed in args.seeds:
            args.seed = seed
            name = os.path.join(args.out, f"{series}_{args.particles}_s{seed}")
            base = run(args.probe, spec_for(series, args, DEFAULT), name + "_default.h5")
            half = run(args.probe, spec_for(series, args, HALVED), name + "_halved.h5")
            ctrl = run(args.probe, spec_for(series, args, DEFAULT, 0.0999), name + "_control.h5")
            print(f"{series:>6} {seed:>4} {np.max(np.abs(base[1])):11.4f} "
                  f"{max_diff(base, half):13.4f} {max_diff(base, ctrl):19.4f}")
            halved.append(on_grid(base, half, grid))
            control.append(on_grid(base, ctrl, grid))
        if len(args.seeds) > 1:
            (mh, sh), (mc, sc) = systematic(halved), systematic(control)
            print(f"{series:>6} mean over {len(args.seeds)} packings: gains halved "
                  f"{mh:+.4f} +- {sh:.4f}, control {mc:+.4f} +- {sc:.4f} (largest |mean| over "
                  "the strain range, standard error there)")


if __name__ == "__main__":
    main()
