#!/usr/bin/python3
"""Particle fluctuations under the body-force constraint against the unconstrained test.

The constraint of Series II-IV acts on the slices' mean displacement only; each particle must stay
as free to move about that mean as in the unconstrained Series I at the same strain. This runs
Series I and Series II on the same packing and seed (bench/run_probe), takes snapshots at the
requested strains, and reports per snapshot the mass-weighted RMS of each particle's displacement
about its slice's mean field (u1 and u2, in D50) and the ratio II / I.

  /usr/bin/python3 bench/constraint/fluctuation_ratio.py [--particles 2000] [--seed 1]
      [--gamma-max 0.02] [--snapshots 0.0025,0.005,0.01,0.02] [--slices 16] [--out DIR]
      [--body-force '{"node_spacing": 3}']   (controller settings for Series II)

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


def spec_for(series, args, snapshots):
    spec = {
        "schema_version": 1,
        "label": f"fluctuation ratio, Series {series}",
        "series": series,
        "seed": args.seed,
        "assembly": {"generate": {"particles": args.particles,
                                  "relaxation": "local_damping"}},  # its results' packings
        "loading": {"gamma_max": args.gamma_max},
        "outputs": {"slices": 32, "profile_interval": args.gamma_max,
                    "timeseries_interval": args.gamma_max / 10, "snapshots": snapshots},
        "numerics": {"threads": 1},
    }
    if series == "II" and args.body_force:
        spec["numerics"]["body_force"] = json.loads(args.body_force)
    return spec


def fluctuation_rms(snap, ref_y, l2, slices, prev=None):
    """Mass-weighted RMS (u1, u2) about each slice's mean field, mass ~ r^2 (unit density);
    with `prev`, of the displacement increment since that snapshot.

    Slices are bins of the reference height X2 (the packing's, by particle id: wrapped current
    heights would put a particle that crossed the periodic seam a whole shear offset away), and a
    slice's mean field is its mass-weighted linear fit u = a + b X2, so that the affine gradient
    across a slice (gamma x thickness) is not counted as fluctuation.
    """
    X2 = ref_y[snap["id"][:]]
    m = snap["r"][:] ** 2
    order = np.argsort(snap["id"][:])
    k = np.minimum((X2 / l2 * slices).astype(int), slices - 1)
    out = []
    for name in ("u1", "u2"):
        u = snap[name][:]
        if prev is not None:  # the increment since the previous snapshot, matched by id
            u = u.copy()
            u[order] -= prev[name][:][np.argsort(prev["id"][:])]
        sq = 0.0
        for s in range(slices):
            sel = k == s
            w, x, v = m[sel], X2[sel], u[sel]
            xm, vm = np.average(x, weights=w), np.average(v, weights=w)
            b = np.sum(w * (x - xm) * (v - vm)) / np.sum(w * (x - xm) ** 2)
            d = v - vm - b * (x - xm)
            sq += np.sum(w * d * d)
        out.append(float(np.sqrt(sq / np.sum(m))))
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--gamma-max", type=float, default=0.02)
    ap.add_argument("--snapshots", default="0.0025,0.005,0.01,0.02")
    ap.add_argument("--slices", type=int, default=16,
                    help="bins in x2 for the mean (16 slices of 2,000 disks: ~125 each)")
    ap.add_argument("--body-force", default="",
                    help="numerics.body_force of the Series II run (JSON), e.g. node spacing")
    ap.add_argument("--out", default=os.path.join(ROOT, "build", "fluctuation_ratio"))
    ap.add_argument("--probe", default=os.path.join(ROOT, "build", "bench", "run_probe"))
    args = ap.parse_args()
    snapshots = [float(s) for s in args.snapshots.split(",")]
    os.makedirs(args.out, exist_ok=True)
    print("# command: /usr/bin/python3 bench/constraint/fluctuation_ratio.py " +
          " ".join(sys.argv[1:]))
    files = {}
    for series in ("I", "II"):
        tag = "" if series == "I" or not args.body_force else "_" + "".join(
            c for c in args.body_force if c.isalnum() or c == ".")
        files[series] = os.path.join(args.out,
                                     f"series_{series}_{args.particles}_s{args.seed}{tag}.h5")
        run_probe(args.probe, spec_for(series, args, snapshots), files[series])
    print(f"# {args.particles} disks, seed {args.seed}, fluctuation about the mean of "
          f"{args.slices} slices (linear fit in each), mass-weighted RMS in D50")
    print("# total: displacement since the start of shear; increment: since the previous snapshot "
          "(free of anything either run did before its first snapshot)")
    print(f"{'gamma':>8} {'':>9} {'I: u1':>9} {'II: u1':>9} {'ratio':>7} {'I: u2':>9} "
          f"{'II: u2':>9} {'ratio':>7}")
    with h5py.File(files["I"], "r") as fi, h5py.File(files["II"], "r") as fii:
        ref_y = fi["assembly/y"][:]  # the same packing in both runs
        l2 = float(fi["assembly"].attrs["l2"])
        names = sorted(fi["snapshots"].keys())
        for i, name in enumerate(names):
            a, b = fi["snapshots"][name], fii["snapshots"][name]
            rows = [("total", None, None)]
            if i > 0:
                rows.append(("increment", fi["snapshots"][names[i - 1]],
                             fii["snapshots"][names[i - 1]]))
            for label, pa, pb in rows:
                a1, a2 = fluctuation_rms(a, ref_y, l2, args.slices, pa)
                b1, b2 = fluctuation_rms(b, ref_y, l2, args.slices, pb)
                print(f"{float(a.attrs['gamma']):8.4f} {label:>9} {a1:9.5f} {b1:9.5f} "
                      f"{b1 / a1:7.3f} {a2:9.5f} {b2:9.5f} {b2 / a2:7.3f}")


if __name__ == "__main__":
    main()
