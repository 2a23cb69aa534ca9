#!/usr/bin/python3
"""Does a constrained series have a quasi-static limit? The rate ladder of Series II (and Series I
on the same packings), per body-force law.

For each packing (seed), law and inertial number I this runs Series II to --gamma-max through
bench/run_probe and prints the means over the seeds of: peak sigma21/p0, sigma21/p0 at 0.5 %, the
fluctuation kinetic energy (mean over the second half of the run), neighbour rebuilds, and the
worst slice and node tracking errors; then the steps between successive rates. A series with a
quasi-static limit has steps that shrink as I falls, and a kinetic energy that falls with I as
Series I's does (~I^2). Series I runs at the same rates as the reference.

  /usr/bin/python3 bench/constraint/rate_convergence.py [--particles 1000] [--seeds 1,2,3]
      [--rates 1e-4,3e-5,1e-5] [--laws projection,pid] [--gamma-max 0.02] [--out DIR]
      [--series III --n 2]   (Series III: B grows to the peak strain gamma-max; sigma21 is then
                              the cell mean, zero by symmetry, so read the tracking columns)

Runs whose spec is unchanged are read back from --out instead of rerun.
"""
import argparse
import json
import os
import sys

import h5py
import numpy as np

from probe_run import run_probe

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))


def spec_for(series, seed, rate, law, args):
    spec = {
        "schema_version": 1,
        "label": f"rate convergence, Series {series}, I = {rate:g}, {law or 'free'}",
        "series": series,
        "seed": seed,
        "assembly": {"generate": {"particles": args.particles}},
        "loading": {"gamma_max": args.gamma_max, "rate": {"inertial_number": rate}},
        "outputs": {"slices": 16, "profile_interval": args.gamma_max / 4,
                    "timeseries_interval": args.gamma_max / 200},
        "numerics": {"threads": args.threads},
    }
    if series == "III":
        spec["loading"]["n"] = args.n
    if law:
        spec["numerics"]["body_force"] = {"law": law}
        if args.update_interval:
            spec["numerics"]["body_force"]["update_interval"] = args.update_interval
    return spec


def measure(path, gamma_max):
    with h5py.File(path, "r") as f:
        ts = f["timeseries"]
        lam = ts["lambda"][:]
        s21 = ts["sigma21"][:]
        ke = ts["kinetic_energy"][:]
        track = ts["tracking_error"][:]
        nodes = ts["tracking_error_nodes"][:]
        summary = json.loads(f.attrs["summary"])
    late = lam >= 0.5 * gamma_max
    return {
        "peak": float(np.max(s21)),
        "s05": float(np.interp(0.005, lam, s21)),
        "ke": float(np.mean(ke[late])),
        "rebuilds": summary["neighbour_rebuilds_this_attempt"],
        "track": float(np.max(track[lam > 0.1 * gamma_max])) if series_has_target(summary) else 0.0,
        "nodes": float(np.max(nodes[lam > 0.1 * gamma_max])) if series_has_target(summary) else 0.0,
        "wall": summary["wall_time_s"],
        "controller_s": summary["time_breakdown_s"]["body_force_controller"],
        "search_s": summary["time_breakdown_s"]["neighbour_search"],
    }


def series_has_target(summary):
    return summary["series"] != "I"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=1000)
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--rates", default="1e-4,3e-5,1e-5")
    ap.add_argument("--laws", default="projection,pid")
    ap.add_argument("--series", default="II")
    ap.add_argument("--n", type=int, default=2)
    ap.add_argument("--gamma-max", type=float, default=0.02)
    ap.add_argument("--update-interval", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-series-i", action="store_true")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "bench-rate-convergence"))
    ap.add_argument("--probe", default=os.path.join(ROOT, "build", "bench", "run_probe"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    seeds = [int(s) for s in args.seeds.split(",")]
    rates = [float(r) for r in args.rates.split(",")]
    laws = [l for l in args.laws.split(",") if l]
    variants = [(args.series, l) for l in laws] + ([] if args.no_series_i else [("I", "")])

    rows = {}
    for series, law in variants:
        for rate in rates:
            per_seed = []
            for seed in seeds:
                spec = spec_for(series, seed, rate, law, args)
                tag = f"{series}_{law or 'free'}_I{rate:g}_s{seed}_N{args.particles}"
                if args.update_interval:
                    tag += f"_u{args.update_interval}"
                out = os.path.join(args.out, tag + ".h5")
                run_probe(args.probe, spec, out)
                per_seed.append(measure(out, args.gamma_max))
            rows[(series, law, rate)] = per_seed
            print(f"  done {series} {law or 'free'} I={rate:g}", file=sys.stderr, flush=True)

    print(f"# command: /usr/bin/python3 bench/constraint/rate_convergence.py --particles "
          f"{args.particles} --seeds {args.seeds} --rates {args.rates} --laws {args.laws} "
          f"--series {args.series}" + (f" --n {args.n}" if args.series == "III" else "") +
          f" --gamma-max {args.gamma_max}" +
          (f" --update-interval {args.update_interval}" if args.update_interval else ""))
    print(f"# means over seeds {args.seeds}; KE: fluctuation kinetic energy (p0 D50^2), mean over "
          f"the second half; KE/KE_I: against Series I at the same rate")
    print("series law        I       peak_s21  s21@0.5%  KE        KE/KE_I  rebuilds  "
          "track    nodes    ctrl_s  search_s wall_s")
    for (series, law, rate), per in rows.items():
        mean = {k: float(np.mean([p[k] for p in per])) for k in per[0]}
        ref = rows.get(("I", "", rate))
        ke_i = float(np.mean([p["ke"] for p in ref])) if ref else float("nan")
        print(f"{series:6s} {law or 'free':10s} {rate:7.1e}  {mean['peak']:.4f}    "
              f"{mean['s05']:.4f}    {mean['ke']:.2e}  {mean['ke'] / ke_i:7.1f}  "
              f"{mean['rebuilds']:8.0f}  {mean['track']:.4f}   {mean['nodes']:.4f}   "
              f"{mean['controller_s']:6.2f}  {mean['search_s']:6.2f}  {mean['wall']:6.1f}")
    print("# steps between successive rates (mean over seeds; per-seed spread in brackets)")
    for series, law in variants:
        for key in ("peak", "s05"):
            steps = []
            for a, b in zip(rates, rates[1:]):
                d = [pa[key] - pb[key] for pa, pb in
                     zip(rows[(series, law, a)], rows[(series, law, b)])]
                steps.append(f"{np.mean(d):+.4f} [{np.min(d):+.4f}, {np.max(d):+.4f}]")
            print(f"{series:6s} {law or 'free':10s} {key:5s} " + "  ".join(steps))


if __name__ == "__main__":
    main()
