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
      [--series III --n 2]   (Series III: B grows to the peak strain gamma-max; its cell-mean
                              sigma21 is zero by symmetry, so the table reads the slice-stress
                              wave instead: its amplitude on the imposed mode, mean over
                              0.1-0.6 gamma-max, "wave")
      [--relaxation fire]     (the packings relaxed by FIRE instead of local damping)
      [--tracking-times 1000,3,1]  (projection law at these numerics.body_force.tracking_time
                              bounds, in inertial times; 1000 does not bind at I >= 1e-5)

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
# The packings of every result in bench/results/ (a spec's default until 2026-12-25, FIRE since).
DEFAULT_RELAXATION = "local_damping"


def spec_for(series, seed, rate, law, args, tracking_time=None):
    spec = {
        "schema_version": 1,
        "label": f"rate convergence, Series {series}, I = {rate:g}, {law or 'free'}",
        "series": series,
        "seed": seed,
        "assembly": {"generate": {"particles": args.particles}},
        "loading": {"gamma_max": args.gamma_max, "rate": {"inertial_number": rate}},
        "outputs": {"slices": 16 if series != "III" else 32,
                    "profile_interval": args.gamma_max / (4 if series != "III" else 20),
                    "timeseries_interval": args.gamma_max / 200},
        "numerics": {"threads": args.threads},
    }
    # Always named: local damping's spec keeps the identity it had while it was the default.
    spec["assembly"]["generate"]["relaxation"] = args.relaxation
    if series == "III":
        spec["loading"]["n"] = args.n
    if law:
        spec["numerics"]["body_force"] = {"law": law}
        if args.update_interval:
            spec["numerics"]["body_force"]["update_interval"] = args.update_interval
        if tracking_time is not None:
            spec["numerics"]["body_force"]["tracking_time"] = tracking_time
    return spec


def wave(f, n, gamma_max):
    """Series III: the slice stress sigma21(x2)/p0's amplitude on the imposed mode (cos and sin of
    2 pi n x2 / l2), mean over the hardening window 0.1-0.6 gamma_max."""
    x2, s = f["profiles/x2"][:], f["profiles/sigma21_strip"][:]
    lam = f["profiles/lambda"][:]
    p0 = -float(np.mean(f["timeseries/sigma22"][:]))
    l2 = (x2[:, 1] - x2[:, 0]) * x2.shape[1]
    th = 2 * np.pi * n * x2 / l2[:, None]
    amp = np.hypot(2 * np.mean(s * np.cos(th), axis=1), 2 * np.mean(s * np.sin(th), axis=1)) / p0
    window = (lam >= 0.1 * gamma_max) & (lam <= 0.6 * gamma_max)
    return float(np.mean(amp[window]))


def measure(path, gamma_max, n):
    with h5py.File(path, "r") as f:
        wave_amplitude = wave(f, n, gamma_max) if "profiles/sigma21_strip" in f else float("nan")
        ts = f["timeseries"]
        lam = ts["lambda"][:]
        s21 = ts["sigma21"][:]
        ke = ts["kinetic_energy"][:]
        track = ts["tracking_error"][:]
        nodes = ts["tracking_error_nodes"][:]
        summary = json.loads(f.attrs["summary"])
    late = lam >= 0.5 * gamma_max
    return {
        "wave": wave_amplitude if summary["series"] == "III" else float("nan"),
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
    ap.add_argument("--tracking-times", default="",
                    help="projection law at these tracking_time bounds (comma-separated)")
    ap.add_argument("--series", default="II")
    ap.add_argument("--n", type=int, default=2)
    ap.add_argument("--gamma-max", type=float, default=0.02)
    ap.add_argument("--update-interval", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--no-series-i", action="store_true")
    ap.add_argument("--relaxation", default=DEFAULT_RELAXATION,
                    choices=[DEFAULT_RELAXATION, "fire"],
                    help="the generator's relaxation of every packing (docs/physics.md)")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "bench-rate-convergence"))
    ap.add_argument("--probe", default=os.path.join(ROOT, "build", "bench", "run_probe"))
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    seeds = [int(s) for s in args.seeds.split(",")]
    rates = [float(r) for r in args.rates.split(",")]
    laws = [l for l in args.laws.split(",") if l]
    times = [float(t) for t in args.tracking_times.split(",") if t]
    variants = ([(args.series, l, None) for l in laws] +
                [(args.series, "projection", t) for t in times] +
                ([] if args.no_series_i else [("I", "", None)]))
    label = lambda law, tt: (law or "free") + (f"@{tt:g}" if tt is not None else "")

    rows = {}
    for series, law, tt in variants:
        for rate in rates:
            per_seed = []
            for seed in seeds:
                spec = spec_for(series, seed, rate, law, args, tt)
                tag = f"{series}_{law or 'free'}_I{rate:g}_s{seed}_N{args.particles}"
                if args.update_interval:
                    tag += f"_u{args.update_interval}"
                if series == "III":
                    tag += f"_n{args.n}"
                if tt is not None:
                    tag += f"_tt{tt:g}"
                if args.relaxation != DEFAULT_RELAXATION:
                    tag += f"_{args.relaxation}"
                out = os.path.join(args.out, tag + ".h5")
                run_probe(args.probe, spec, out)
                per_seed.append(measure(out, args.gamma_max, args.n))
            rows[(series, law, tt, rate)] = per_seed
            print(f"  done {series} {label(law, tt)} I={rate:g}", file=sys.stderr, flush=True)

    print(f"# command: /usr/bin/python3 bench/constraint/rate_convergence.py --particles "
          f"{args.particles} --seeds {args.seeds} --rates {args.rates} --laws {args.laws} "
          + (f"--relaxation {args.relaxation} " if args.relaxation != DEFAULT_RELAXATION else "") +
          f"--series {args.series}" + (f" --n {args.n}" if args.series == "III" else "") +
          f" --gamma-max {args.gamma_max}" +
          (f" --update-interval {args.update_interval}" if args.update_interval else "") +
          (f" --tracking-times {args.tracking_times}" if times else ""))
    print(f"# means over seeds {args.seeds}; KE: fluctuation kinetic energy (p0 D50^2), mean over "
          f"the second half; KE/KE_I: against Series I at the same rate")
    print("series law             I       peak_s21  s21@0.5%  wave    KE        KE/KE_I  rebuilds  "
          "track    nodes    ctrl_s  search_s wall_s")
    for (series, law, tt, rate), per in rows.items():
        mean = {k: float(np.mean([p[k] for p in per])) for k in per[0]}
        ref = rows.get(("I", "", None, rate))
        ke_i = float(np.mean([p["ke"] for p in ref])) if ref else float("nan")
        print(f"{series:6s} {label(law, tt):15s} {rate:7.1e}  {mean['peak']:.4f}    "
              f"{mean['s05']:.4f}    {mean['wave']:.4f}  {mean['ke']:.2e}  {mean['ke'] / ke_i:7.1f}  "
              f"{mean['rebuilds']:8.0f}  {mean['track']:.4f}   {mean['nodes']:.4f}   "
              f"{mean['controller_s']:6.2f}  {mean['search_s']:6.2f}  {mean['wall']:6.1f}")
    print("# steps between successive rates (mean +- standard error over seeds; per-seed range in "
          "brackets)")
    for series, law, tt in variants:
        for key in ("wave",) if series == "III" else ("peak", "s05"):
            steps = []
            for a, b in zip(rates, rates[1:]):
                d = [pa[key] - pb[key] for pa, pb in
                     zip(rows[(series, law, tt, a)], rows[(series, law, tt, b)])]
                se = np.std(d, ddof=1) / np.sqrt(len(d)) if len(d) > 1 else float("nan")
                steps.append(f"{np.mean(d):+.4f} +- {se:.4f} [{np.min(d):+.4f}, {np.max(d):+.4f}]")
            print(f"{series:6s} {label(law, tt):15s} {key:5s} " + "  ".join(steps))


if __name__ == "__main__":
    main()
