#!/usr/bin/python3
"""Speed against error for demlab and LAMMPS on the same scene: uniform shear of one packing at
constant sigma22, in the LAMMPS-compatible scene of bench/lammps (viscous contact damping, the
same kn, kt, mu, dt and servo in both codes; LAMMPS has no local non-viscous damping, so the
Series II ladder of run.py cannot include it like with like).

Usage (from the repository root, after scripts/build):
  /usr/bin/python3 bench/speed_vs_error/lammps_front.py --particles 2000 [--rates 1e-3 5e-4 2.5e-4]
      [--reference 6.25e-5] [--gamma-max 0.02] [--out DIR]

For each rate (shear rate = inertial number for d = rho = p0 = 1) it runs lammps_compare once:
both codes, one core each. The reference is demlab alone at --reference (lammps_compare
--demlab-only). Error of a run: max |s12/p0 - reference| on the reference's strains, over the
hardening branch (up to where the reference first reaches 95 % of its maximum; past it single
slip events decorrelate any two runs) and, for information, over the whole run. Sample 0 is left
out (at step 0 the two codes' relative velocities differ by the affine field, see
bench/lammps/README.md). Time: CPU seconds of each code's time-stepping loop.
Prints a table, writes lammps_front.csv, .png and .svg into --out.
"""
import argparse
import csv
import os
import re
import subprocess
import sys

import numpy as np

from run import hardening_end  # the same error window as the Series II ladder

REPEAT = re.compile(r"# repeat 1: demlab loop ([\d.]+) s \(cpu ([\d.]+)\); "
                    r"LAMMPS loop ([\d.]+) s \(cpu ([\d.]+)\)")
ALONE = re.compile(r"# demlab only: loop ([\d.]+) s \(cpu ([\d.]+)\)")


def compare(a, rate, demlab_only=False):
    work = os.path.join(a.out, f"I{rate:g}" + ("_ref" if demlab_only else ""))
    cmd = [a.compare, "--particles", str(a.particles), "--inertial", repr(rate), "--gamma-max",
           repr(a.gamma_max), "--repeats", "1", "--workdir", work]
    if demlab_only:
        cmd.append("--demlab-only")
    log = work + ".txt"
    if os.path.exists(log) and open(log).readline().startswith("# command") and \
            open(log + ".cmd").read() == " ".join(cmd):
        text = open(log).read()  # the same command already ran into this --out
    else:
        os.makedirs(work, exist_ok=True)
        p = subprocess.run(cmd, capture_output=True, text=True)
        if p.returncode != 0:
            sys.exit(f"{' '.join(cmd)} failed:\n{p.stderr[-2000:]}")
        text = p.stdout
        open(log, "w").write(text)
        open(log + ".cmd", "w").write(" ".join(cmd))
    rows = [l.split() for l in text.splitlines() if re.match(r"^\s+\d+\.\d{4}\s", l)]
    gamma = np.array([float(r[0]) / 100 for r in rows])
    if demlab_only:
        m = ALONE.search(text)
        return {"gamma": gamma, "demlab": np.array([float(r[2]) for r in rows]),
                "demlab_cpu": float(m.group(2))}
    m = REPEAT.search(text)
    return {"gamma": gamma, "demlab": np.array([float(r[2]) for r in rows]),
            "lammps": np.array([float(r[3]) for r in rows]),
            "demlab_cpu": float(m.group(2)), "lammps_cpu": float(m.group(4))}


def errors(ref, gamma, s12):
    g, r = ref["gamma"][1:], ref["demlab"][1:]
    hardening = hardening_end(r)
    d = np.abs(np.interp(g, gamma, s12) - r)
    return d[:hardening + 1].max(), d.max(), g[hardening]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--rates", type=float, nargs="+", default=[1e-3, 5e-4, 2.5e-4])
    ap.add_argument("--reference", type=float, default=6.25e-5)
    ap.add_argument("--gamma-max", type=float, default=0.02)
    ap.add_argument("--compare", default="build/bench/lammps/lammps_compare")
    ap.add_argument("--out", default="build/lammps_front")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    print(f"# command: /usr/bin/python3 bench/speed_vs_error/lammps_front.py --particles "
          f"{a.particles} --rates {' '.join(f'{r:g}' for r in a.rates)} --reference "
          f"{a.reference:g} --gamma-max {a.gamma_max:g}")
    ref = compare(a, a.reference, demlab_only=True)
    rows = []
    for rate in a.rates:
        run = compare(a, rate)
        for code in ("demlab", "lammps"):
            e_h, e_all, g_h = errors(ref, run["gamma"], run[code])
            rows.append({"code": code, "rate": rate, "cpu_s": run[code + "_cpu"],
                         "err_hardening": e_h, "err_whole": e_all, "hardening_to": g_h})
    print(f"# reference: demlab alone at I = {a.reference:g}, {ref['demlab_cpu']:.1f} s CPU; "
          f"peak s12/p0 {ref['demlab'].max():.4f}; hardening branch up to gamma "
          f"{rows[0]['hardening_to']:.4f}")
    print(f"{'code':>7} {'I':>8} {'cpu s':>8} {'err to 95% peak':>16} {'err 0..gmax':>12}")
    for r in rows:
        print(f"{r['code']:>7} {r['rate']:>8g} {r['cpu_s']:>8.2f} {r['err_hardening']:>16.4f} "
              f"{r['err_whole']:>12.4f}")
    for rate in a.rates:
        d, l = (next(r for r in rows if r["code"] == c and r["rate"] == rate)
                for c in ("demlab", "lammps"))
        print(f"# I = {rate:g}: LAMMPS / demlab CPU {l['cpu_s'] / d['cpu_s']:.2f}")
    with open(os.path.join(a.out, "lammps_front.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    plot(rows, a)


def plot(rows, a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4.5))
    for code, marker in (("demlab", "o"), ("lammps", "s")):
        pts = sorted((r for r in rows if r["code"] == code), key=lambda r: r["cpu_s"])
        ax.plot([r["cpu_s"] for r in pts], [r["err_hardening"] for r in pts], marker=marker,
                label="LAMMPS gran/hooke/history" if code == "lammps" else "demlab")
        for r in pts:
            ax.annotate(f"I={r['rate']:g}", (r["cpu_s"], r["err_hardening"]), fontsize=7,
                        xytext=(3, 3), textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("CPU time of the time-stepping loop (s, one core)")
    ax.set_ylabel("max |σ21/p0 − reference|, hardening branch")
    ax.set_title(f"Uniform shear, {a.particles} disks, viscous damping, same scene")
    ax.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(a.out, f"lammps_front.{ext}"), dpi=120)


if __name__ == "__main__":
    sys.exit(main())
