#!/usr/bin/python3
"""Speed against error: a ladder of loading rates, time-step fractions and damping settings for
Series II and Series III (n = 8), each compared with the slowest, finest run of its series.

Usage (from the repository root, after scripts/build):
  /usr/bin/python3 bench/speed_vs_error/run.py --particles 2000 [--series II III] [--out DIR]

Each setting changes one knob of the default (I = 1e-4, time_step_fraction 0.3, local damping
0.02, the schema's defaults since 2026-12-18), and "former default" is the one before (fraction
0.1, damping 0.1); the reference is I = 1e-5 with fraction 0.05 and damping 0.1. Errors, over gamma up to the reference's
peak of sigma21 (the hardening branch, up to where the reference first reaches 95 % of its
maximum: before it a curve is deterministic; past it single slip events make runs differ and
one run per setting says little):
  sigma21    max |sigma21/p0 - ref|, the run interpolated onto the reference's gamma samples;
             for Series III (cell-mean sigma21 ~0) the slice-stress wave's amplitude on the
             imposed mode, from twenty profile rows
  dilation   max |volumetric strain - ref| (absolute strain)
  G'         relative error of the small-strain modulus (slope of sigma21/p0 over gamma <= 1e-3)
  tracking   the run's max body-force tracking error (fraction of the current amplitude)
  sigma22    the servo's hold of the boundary condition, max |sigma22/target - 1|, same window
The Pareto front is taken on the step count (see pareto()); the plot shows CPU time.
With --seeds S1 S2 ..., runs the --settings (by name) on several packings instead, each against
its own reference, and prints the hardening-branch error and the plateau's mean difference past
the peak (and the signed relative G' difference) as means with standard errors over the packings
(Series II).
With --validate TOL, runs one held-out case instead: a packing of another seed (--seed), the
request {"accuracy": {"sigma21_abs": TOL}} (the runner picks the numerics from its calibration)
and the reference, and prints the achieved error against the tolerance.

Time: CPU seconds of the run (user + sys of the child: steadier than wall time on a shared
machine) and its wall seconds. --jobs N runs N settings at once, one core each. Prints a table
and the Pareto front (CPU time against the sigma21 error), writes table.csv, pareto.png and
pareto.svg into --out.
"""
import argparse
import hashlib
import csv
import json
import os
import re
import subprocess
import sys
import time

import h5py
import numpy as np

DEFAULT = {"I": 1e-4, "fraction": 0.3, "damping": 0.02}
SERIES_III_WAVE = {"n": 8, "phi": 0.0}  # the mode of the Series III scene
REFERENCE = {"I": 1e-5, "fraction": 0.05, "damping": 0.1}
REFERENCE_SETTING = {k: v for k, v in REFERENCE.items() if v != DEFAULT[k]}  # as a ladder knob

# The reference's own check: the same numerics at a third of its rate (--slower-reference). Its
# error against the reference says how far the reference itself is from the quasi-static limit.
SLOWER_REFERENCE = dict(REFERENCE, I=REFERENCE["I"] / 3)
FORMER_DEFAULT = {"fraction": 0.1, "damping": 0.1}
LADDER = (
    [{"I": i} for i in (1e-3, 3e-4, 3e-5)]
    + [{"fraction": f} for f in (0.1, 0.2)]
    + [{"damping": d} for d in (0.05, 0.1, 0.2, 0.4)]
    # the former default, and its rates (the accuracy calibration's settings before)
    + [FORMER_DEFAULT]
    + [dict(FORMER_DEFAULT, I=i) for i in (1e-3, 3e-5)]
)


def spec_for(series, particles, gamma_max, setting, seed=1, accuracy=None):
    s = dict(DEFAULT, **setting)
    loading = {"gamma_max": gamma_max}
    numerics = {"threads": 1}
    if accuracy is None:
        numerics["local_damping"] = s["damping"]
        loading["rate"] = {"inertial_number": s["I"]}
        numerics["time_step_fraction"] = s["fraction"]
    if series == "III":
        loading.update(SERIES_III_WAVE)
    spec = {
        "schema_version": 1,
        "label": f"speed_vs_error {series} {setting}",
        "series": series,
        "seed": seed,
        "assembly": {"generate": {"particles": particles,
                                  "relaxation": "local_damping"}},  # its results' packings
        "loading": loading,
        # Series III's error is read off the slice-stress profiles: twenty rows over the run.
        # At least 200 rows: a short run (moduli, gamma_max 0.002) needs them for G' over 0.1 %.
        "outputs": {"slices": 32, "timeseries_interval": min(1e-4, gamma_max / 200),
                    "profile_interval": gamma_max / 20 if series == "III" else gamma_max},
        "numerics": numerics,
    }
    if accuracy is not None:
        spec["accuracy"] = {"sigma21_abs": accuracy}
    return spec


def run(probe, spec, out_h5, workdir):
    return run_all(probe, [(spec, out_h5)], workdir, 1)[out_h5]


# The experiment schema holds the defaults a spec leaves out: a run is reused only under the schema
# it ran with (a default added or changed since, as numerics.body_force.tracking_time, would
# otherwise pass an old run off as today's).
SCHEMA = os.path.join(os.path.dirname(__file__), "..", "..", "proto", "schemas",
                      "experiment.schema.json")


def schema_digest():
    return hashlib.sha256(open(SCHEMA, "rb").read()).hexdigest()


def run_all(probe, tasks, workdir, jobs):
    """Runs (spec, out_h5) tasks, up to `jobs` at once (one core each: single-thread runs on a
    2-core machine slow each other by < 1 %); each child's own CPU time comes from wait4."""
    results, pending, running = {}, [], {}
    digest = schema_digest()
    for spec, out_h5 in tasks:
        path = os.path.join(workdir, os.path.basename(out_h5) + ".json")
        ran_under = out_h5 + ".schema"
        if (os.path.exists(out_h5) and os.path.exists(path) and json.load(open(path)) == spec
                and os.path.exists(ran_under) and open(ran_under).read() == digest):
            results[out_h5] = reuse(out_h5)  # the same spec already ran into this --out
            continue
        with open(ran_under, "w") as f:
            f.write(digest)
        # Another spec's result under this name must go before the sidecar names the new spec:
        # should the new run fail, a stale file would otherwise pass for its result.
        if os.path.exists(out_h5):
            os.remove(out_h5)
        with open(path, "w") as f:
            json.dump(spec, f)
        pending.append((path, out_h5))
    while pending or running:
        while pending and len(running) < jobs:
            path, out_h5 = pending.pop(0)
            logs = (open(out_h5 + ".stdout", "w"), open(out_h5 + ".stderr", "w"))
            proc = subprocess.Popen([probe, path, out_h5], stdout=logs[0], stderr=logs[1])
            # The Popen object is kept: one that is dropped while its child runs is reaped by the
            # next Popen's cleanup, wait4 below never sees that child, and its slot stays taken
            # (with --jobs 2, the runs went one at a time after the first two).
            running[proc.pid] = (proc, logs, path, out_h5, time.monotonic())
        pid, status, usage = os.wait4(-1, 0)
        if pid not in running:
            continue
        proc, logs, path, out_h5, t0 = running.pop(pid)
        proc.returncode = os.waitstatus_to_exitcode(status)  # reaped here, not by Popen
        wall = time.monotonic() - t0
        for f in logs:
            f.close()
        if os.waitstatus_to_exitcode(status) != 0:
            sys.exit(f"run_probe failed for {path}:\n{open(out_h5 + '.stderr').read()[-2000:]}")
        stdout = open(out_h5 + ".stdout").read()
        summary = json.loads(stdout[stdout.index("{"):])
        cpu = usage.ru_utime + usage.ru_stime
        with open(out_h5 + ".cpu", "w") as f:
            json.dump({"cpu": cpu, "wall": wall}, f)
        results[out_h5] = (summary, read_series(out_h5), cpu, wall)
    return results


def reuse(out_h5):
    times = {"cpu": float("nan"), "wall": float("nan")}
    if os.path.exists(out_h5 + ".cpu"):
        times = json.load(open(out_h5 + ".cpu"))
    with h5py.File(out_h5, "r") as f:
        summary = json.loads(f.attrs["summary"])
    return summary, read_series(out_h5), times["cpu"], times["wall"]


def read_series(out_h5):
    """The time series, and the slice-stress profiles with their heights."""
    with h5py.File(out_h5, "r") as f:
        ts = {k: f["timeseries/" + k][:] for k in ("gamma", "lambda", "sigma21", "sigma22",
                                                   "volumetric_strain", "stage")}
        for k in ("lambda", "sigma21_strip", "x2"):
            ts["profile_" + k] = f["profiles/" + k][:]
    return ts


def hardening_end(values):
    """Index of the first sample that reaches 95 % of the curve's maximum: the end of the
    hardening branch, over which errors are taken. The maximum itself can sit anywhere on the
    plateau of slip events that follows (at 2,000 disks it was the run's last sample), and
    errors there measure which slip events happened, not the numerics."""
    return int(np.argmax(values >= 0.95 * np.max(values)))


def mode_amplitude(ts, n=SERIES_III_WAVE["n"], phi=SERIES_III_WAVE["phi"]):
    """Series III's measure: per profile row, the amplitude of the slice stress sigma21(x2)/p0
    on the imposed mode (cos and sin of k x2 - phi), against the driving measure. A sinusoid
    with A = 0 has a cell-mean sigma21 of ~0; its stress is this wave."""
    x2, s = ts["profile_x2"], ts["profile_sigma21_strip"]
    p0 = -np.mean(ts["sigma22"])
    h = x2[:, 1] - x2[:, 0]
    l2 = h * x2.shape[1]
    th = 2 * np.pi * n * x2 / l2[:, None] - phi
    c = 2 * np.mean(s * np.cos(th), axis=1)
    d = 2 * np.mean(s * np.sin(th), axis=1)
    return ts["profile_lambda"], np.hypot(c, d) / p0


def errors_iii(ref_ts, ts):
    """max |amplitude - reference| over the reference's hardening branch (as errors())."""
    lr, ar = mode_amplitude(ref_ts)
    l, a = mode_amplitude(ts)
    peak = lr[hardening_end(ar)]
    m = (lr > 0) & (lr <= peak)
    return np.max(np.abs(np.interp(lr[m], l, a) - ar[m])), peak, np.max(ar)


def curve(ts):
    """The driving measure and the curves, one row per output, sorted by the measure."""
    lam = ts["lambda"]
    order = np.argsort(lam, kind="stable")
    p0 = -np.mean(ts["sigma22"])
    return lam[order], ts["sigma21"][order] / p0, ts["volumetric_strain"][order]


def modulus(lam, s21, upto=1e-3):
    m = (lam > 0) & (lam <= upto)
    return np.polyfit(lam[m], s21[m], 1)[0]


def errors(ref, run_):
    """Errors over the reference's hardening branch (hardening_end)."""
    lr, sr, vr = ref
    l, s, v = run_
    peak = lr[hardening_end(sr)]
    m = lr <= peak
    e_s = np.max(np.abs(np.interp(lr[m], l, s) - sr[m]))
    e_v = np.max(np.abs(np.interp(lr[m], l, v) - vr[m]))
    g_ref = modulus(lr, sr)
    e_g = abs(modulus(l, s) - g_ref) / abs(g_ref)
    return e_s, e_v, e_g, peak, np.max(sr)


def pareto(rows):
    """Settings no other setting beats on both cost and sigma21 error. The cost is the step
    count: within one scene every step costs the same (the knobs change no work per step), so
    CPU time is steps times a constant plus the VM's noise, which for settings of equal steps
    (the damping knob) was 4.0-4.5 s and decided the front by chance."""
    def beats(o, r):
        return (o["steps"] <= r["steps"] and o["err_sigma21"] <= r["err_sigma21"]
                and (o["steps"] < r["steps"] or o["err_sigma21"] < r["err_sigma21"]))
    return [r for r in rows if not any(beats(o, r) for o in rows if o is not r)]


def sigma22_hold(ts, upto, target=-1.0):
    """The servo's boundary-condition error: max |sigma22/target - 1| over gamma <= upto."""
    m = ts["lambda"] <= upto
    return float(np.max(np.abs(ts["sigma22"][m] / target - 1.0)))


def name(setting):
    rest = dict(setting)
    former = all(rest.get(k) == v for k, v in FORMER_DEFAULT.items())
    if former:
        for k in FORMER_DEFAULT:
            del rest[k]
    text = ", ".join(f"{k}={v:g}" for k, v in rest.items())
    if former:
        return "former default" + (f", {text}" if text else "")
    return text or "default"


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--particles", type=int, default=2000)
    ap.add_argument("--series", nargs="+", default=["II"])
    ap.add_argument("--gamma-max", type=float, default=0.04)
    ap.add_argument("--probe", default="build/bench/run_probe")
    ap.add_argument("--out", default="build/speed_vs_error")
    ap.add_argument("--validate", type=float, help="tolerance of a held-out accuracy-targeted run")
    ap.add_argument("--seed", type=int, default=2, help="packing seed of the held-out case")
    ap.add_argument("--jobs", type=int, default=1, help="runs at once (one core each)")
    ap.add_argument("--slower-reference", action="store_true",
                    help="also run the reference's numerics at a third of its rate (3x its cost)")
    ap.add_argument("--seeds", type=int, nargs="+",
                    help="several packings: per-seed errors and the plateau past the peak, as "
                         "means with standard errors over the seeds (Series II or III)")
    ap.add_argument("--settings", default="default,former default,I=0.001,I=3e-05",
                    help="with --seeds: the ladder settings to run, by name")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    if a.validate is not None:
        return validate(a)
    if a.seeds:
        return over_seeds(a)
    print(f"# command: /usr/bin/python3 bench/speed_vs_error/run.py --particles {a.particles} "
          f"--series {' '.join(a.series)} --gamma-max {a.gamma_max} --jobs {a.jobs}"
          f"{' --slower-reference' if a.slower_reference else ''}")
    rows = []
    settings = [{}] + LADDER + ([{k: v for k, v in SLOWER_REFERENCE.items() if v != DEFAULT[k]}]
                                if a.slower_reference else [])
    tasks = []  # the references first: they are the longest runs
    for series in a.series:
        tasks.append((spec_for(series, a.particles, a.gamma_max, REFERENCE_SETTING),
                      os.path.join(a.out, f"{series}_ref.h5")))
    for series in a.series:
        tasks += [(spec_for(series, a.particles, a.gamma_max, setting),
                   os.path.join(a.out, f"{series}_{k}.h5")) for k, setting in enumerate(settings)]
    # One short run first makes (or finds) the packing in the assembly cache, so that no timed
    # run pays for generating it, nor two parallel runs race to generate it.
    run(a.probe, spec_for(a.series[0], a.particles, 1e-4, {}), os.path.join(a.out, "prepare.h5"),
        a.out)
    results = run_all(a.probe, tasks, a.out, a.jobs)
    for series in a.series:
        summary, ts, cpu, wall = results[os.path.join(a.out, f"{series}_ref.h5")]
        ref, ref_ts = curve(ts), ts
        print(f"# Series {series}, {a.particles} disks: reference {name(REFERENCE_SETTING)}: "
              f"{summary['steps']} steps, {cpu:.1f} s CPU")
        for k, setting in enumerate(settings):
            summary, ts, cpu, wall = results[os.path.join(a.out, f"{series}_{k}.h5")]
            e_s, e_v, e_g, peak, peak_s = errors(ref, curve(ts))
            if series == "III":  # the stress wave, not the cell mean (~0); no G' either
                e_s, peak, peak_s = errors_iii(ref_ts, ts)
                e_g = float("nan")
            rows.append({"series": series, "setting": name(setting), "steps": summary["steps"],
                         "cpu_s": cpu, "wall_s": wall, "err_sigma21": e_s, "err_dilation": e_v,
                         "err_Gprime_rel": e_g,
                         "tracking_max": summary.get("max_tracking_error", float("nan")),
                         "sigma22_hold": sigma22_hold(ts, peak),
                         "ref_peak_gamma": peak, "ref_peak_sigma21": peak_s})
    hdr = ("series", "setting", "steps", "cpu_s", "wall_s", "err_sigma21", "err_dilation",
           "err_Gprime_rel", "tracking_max", "sigma22_hold")
    print(f"{'series':>6} {'setting':>16} {'steps':>9} {'cpu s':>8} {'wall s':>8} "
          f"{'|dsigma21|/p0':>13} {'|d eps_v|':>10} {'dG/G':>8} {'tracking':>9} "
          f"{'sigma22':>8} pareto")
    for series in a.series:
        sr = [r for r in rows if r["series"] == series]
        front = pareto(sr)
        for r in sr:
            r["pareto"] = r in front
            print(f"{r['series']:>6} {r['setting']:>16} {r['steps']:>9} {r['cpu_s']:>8.1f} "
                  f"{r['wall_s']:>8.1f} {r['err_sigma21']:>13.2e} {r['err_dilation']:>10.2e} "
                  f"{r['err_Gprime_rel']:>8.2%} {r['tracking_max']:>9.2%} "
                  f"{r['sigma22_hold']:>8.2%} {'*' if r['pareto'] else ''}")
        print(f"# Series {series}: reference peak sigma21/p0 {sr[0]['ref_peak_sigma21']:.4f}; "
              f"errors up to gamma {sr[0]['ref_peak_gamma']:.4f}, where it first reaches 95 % "
              f"of that")
        if series == "III":
            print("# Series III: the sigma21 columns are the slice-stress wave's amplitude on the "
                  "imposed mode (sigma21(x2)/p0 projected on cos and sin of k x2 - phi), and its "
                  "peak; G' is not defined for it")
    with open(os.path.join(a.out, "table.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(hdr) + ["pareto"], extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    plot(rows, a)


def plateau_difference(ref, run_):
    """Past the reference's hardening branch single slip events make runs differ, so one run
    says little: the mean of sigma21/p0 over (end of hardening, gamma_max] against the
    reference's mean over the same strains, to be averaged over packings."""
    lr, sr, _ = ref
    l, s, _ = run_
    m = (lr > lr[hardening_end(sr)]) & (lr <= min(lr[-1], l[-1]))
    return float(np.mean(np.interp(lr[m], l, s)) - np.mean(sr[m]))


def modulus_difference(ref, run_, upto=1e-3):
    """Signed relative difference of the small-strain modulus (modulus()) from the reference's."""
    g_ref = modulus(ref[0], ref[1], upto)
    return float((modulus(run_[0], run_[1], upto) - g_ref) / g_ref)


def over_seeds(a):
    """The chosen settings on several packings, each against its own reference: the
    hardening-branch error and the plateau's mean difference, as mean +- standard error."""
    series = a.series[0]
    if a.series != [series] or series not in ("II", "III"):
        sys.exit("--seeds: one --series, II or III")
    if series == "III":
        return over_seeds_iii(a)
    chosen, out_of, results = run_over_seeds(a, "II")
    per = {name(s): {"hard": [], "plateau": [], "cpu": [], "modulus": [], "modulus_5e-4": []}
           for s in chosen}
    se = lambda v: float(np.std(v, ddof=1) / np.sqrt(len(v)))
    for seed in a.seeds:
        ref = curve(results[out_of(seed, REFERENCE_SETTING)][1])
        for s in chosen:
            _, ts, cpu, _ = results[out_of(seed, s)]
            e_s, _, _, peak, _ = errors(ref, curve(ts))
            d = plateau_difference(ref, curve(ts))
            g = modulus_difference(ref, curve(ts))
            g5 = modulus_difference(ref, curve(ts), 5e-4)  # the reproduction's window
            per[name(s)]["modulus"].append(g)
            per[name(s)]["modulus_5e-4"].append(g5)
            per[name(s)]["hard"].append(e_s)
            per[name(s)]["plateau"].append(d)
            per[name(s)]["cpu"].append(cpu)
            print(f"#   seed {seed:>2} {name(s):>22}: hardening max |dsigma21|/p0 {e_s:.4f} "
                  f"(up to gamma {peak:.4f}), plateau mean difference {d:+.4f}, G' {g:+.4f} "
                  f"(over gamma <= 5e-4: {g5:+.4f}), "
                  f"CPU {cpu:.1f} s")
    k = len(a.seeds)
    print(f"{'setting':>22} {'cpu s':>7} {'hardening err':>20} {'plateau mean diff':>22} "
          f"{'dG/G':>20} {'max |dG/G|':>10} {'same, gamma <= 5e-4':>20}  "
          f"(mean +- standard error over {k} packings)")
    for s in chosen:
        r = per[name(s)]
        h, p, g = np.array(r["hard"]), np.array(r["plateau"]), np.array(r["modulus"])
        g5 = np.array(r["modulus_5e-4"])
        print(f"{name(s):>22} {np.mean(r['cpu']):>7.1f} {h.mean():>10.4f} +- {se(h):.4f} "
              f"{p.mean():>+12.4f} +- {se(p):.4f} {g.mean():>+10.4f} +- {se(g):.4f} "
              f"{np.max(np.abs(g)):>10.4f} {np.max(np.abs(g5)):>20.4f}"
              f"{'  (plateau within 2 s.e. of 0)' if abs(p.mean()) <= 2 * se(p) else ''}")
    return 0


def chosen_settings(a):
    wanted = re.split(r",(?! )", a.settings)  # "former default, I=3e-05" is one name
    chosen = [s for s in [{}] + LADDER if name(s) in wanted]
    missing = set(wanted) - {name(s) for s in chosen}
    if missing:
        sys.exit(f"--settings: unknown {sorted(missing)} (known: "
                 f"{', '.join(name(s) for s in [{}] + LADDER)})")
    return chosen


def run_over_seeds(a, series):
    """Prints the command, makes each seed's packing, then runs every seed's reference and the
    chosen settings (references first: they take longest). Returns the settings, the payload
    path of (seed, setting) and run_all's results by path."""
    print(f"# command: /usr/bin/python3 bench/speed_vs_error/run.py --particles {a.particles} "
          f"--series {series} --gamma-max {a.gamma_max} --jobs {a.jobs} --seeds "
          f"{' '.join(map(str, a.seeds))} --settings '{a.settings}'")
    chosen = chosen_settings(a)

    def out_of(seed, setting):
        label = "ref" if setting is REFERENCE_SETTING else name(setting).replace(" ", "_")
        return os.path.join(a.out, f"{series}_s{seed}_{label}.h5")

    tasks = []
    for seed in a.seeds:
        run(a.probe, spec_for(series, a.particles, 1e-4, {}, seed=seed),
            os.path.join(a.out, f"prepare_s{seed}.h5"), a.out)
        tasks.append((spec_for(series, a.particles, a.gamma_max, REFERENCE_SETTING, seed=seed),
                      out_of(seed, REFERENCE_SETTING)))
    for seed in a.seeds:
        tasks += [(spec_for(series, a.particles, a.gamma_max, s, seed=seed), out_of(seed, s))
                  for s in chosen]
    return chosen, out_of, run_all(a.probe, tasks, a.out, a.jobs)


def over_seeds_iii(a):
    """Series III on several packings: each setting's wave-amplitude error against the packing's
    own reference, as mean +- standard error. A rate that is converged shows no trend with the
    rate: its error is the packing's run-to-run floor, the same at every rate below it."""
    chosen, out_of, results = run_over_seeds(a, "III")
    per = {name(s): {"err": [], "cpu": [], "tracking": []} for s in chosen}
    for seed in a.seeds:
        _, ref_ts, ref_cpu, _ = results[out_of(seed, REFERENCE_SETTING)]
        for s in chosen:
            summary, ts, cpu, _ = results[out_of(seed, s)]
            err, peak, peak_a = errors_iii(ref_ts, ts)
            per[name(s)]["err"].append(err)
            per[name(s)]["cpu"].append(cpu)
            per[name(s)]["tracking"].append(summary.get("max_tracking_error", float("nan")))
            print(f"#   seed {seed:>2} {name(s):>22}: max |d wave|/p0 {err:.4f} (up to lambda "
                  f"{peak:.4f}; reference peak {peak_a:.4f}, reference CPU {ref_cpu:.0f} s), "
                  f"CPU {cpu:.1f} s")
    se = lambda v: float(np.std(v, ddof=1) / np.sqrt(len(v)))
    print(f"{'setting':>22} {'cpu s':>7} {'max |d wave|/p0':>20} {'tracking max':>13}  "
          f"(mean +- standard error over {len(a.seeds)} packings)")
    for s in chosen:
        r = per[name(s)]
        e = np.array(r["err"])
        print(f"{name(s):>22} {np.mean(r['cpu']):>7.1f} {e.mean():>10.4f} +- {se(e):.4f} "
              f"{np.nanmax(r['tracking']):>13.2%}")
    return 0


def validate(a):
    print(f"# command: /usr/bin/python3 bench/speed_vs_error/run.py --particles {a.particles} "
          f"--series {a.series[0]} --gamma-max {a.gamma_max} --validate {a.validate} "
          f"--seed {a.seed}")
    series = a.series[0]
    _, ts, cpu_ref, _ = run(a.probe, spec_for(series, a.particles, a.gamma_max, REFERENCE_SETTING,
                                              seed=a.seed), os.path.join(a.out, "held_ref.h5"),
                            a.out)
    summary, ts_run, cpu, _ = run(a.probe, spec_for(series, a.particles, a.gamma_max, {},
                                                    seed=a.seed, accuracy=a.validate),
                                  os.path.join(a.out, "held_acc.h5"), a.out)
    e_s, e_v, e_g, peak, _ = errors(curve(ts), curve(ts_run))
    acc = summary["accuracy"]
    print(f"Series {series}, {a.particles} disks, seed {a.seed}: tolerance {a.validate}, chosen "
          f"I = {acc['inertial_number']:g}, time_step_fraction {acc['time_step_fraction']:g}, "
          f"local_damping {acc.get('local_damping', 0.1):g} "
          f"(expected {acc['expected_sigma21_error']:.3g}); achieved max |dsigma21|/p0 = "
          f"{e_s:.3g} up to gamma {peak:.4f}: {'within' if e_s <= a.validate else 'OUTSIDE'} "
          f"the tolerance; CPU {cpu:.1f} s (reference {cpu_ref:.1f} s)")
    return 0 if e_s <= a.validate else 1


def plot(rows, a):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, len(a.series), figsize=(6 * len(a.series), 4.5), squeeze=False)
    for ax, series in zip(axes[0], a.series):
        sr = [r for r in rows if r["series"] == series]
        for knob, marker in (("I=", "o"), ("fraction=", "s"), ("damping=", "^"), ("default", "*"),
                             ("former default", "x")):
            pts = [r for r in sr if r["setting"].startswith(knob)]
            ax.scatter([r["cpu_s"] for r in pts], [r["err_sigma21"] for r in pts], marker=marker,
                       s=80 if knob == "default" else 40, label=knob.rstrip("="))
            for r in pts:
                ax.annotate(r["setting"].split("=")[-1] if "=" in r["setting"] else "",
                            (r["cpu_s"], r["err_sigma21"]),
                            fontsize=7, xytext=(3, 3), textcoords="offset points")
        front = sorted((r for r in sr if r["pareto"]), key=lambda r: r["cpu_s"])
        ax.plot([r["cpu_s"] for r in front], [r["err_sigma21"] for r in front], "k--", lw=0.8,
                label="Pareto front")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("CPU time of the run (s)")
        ax.set_ylabel("max |σ21/p0 − reference| up to the peak" if series != "III" else
                      "max |stress-wave amplitude/p0 − reference| up to the peak")
        ax.set_title(f"Series {series}, {a.particles} disks, γ ≤ peak")
        ax.legend(fontsize=8)
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(a.out, f"pareto.{ext}"), dpi=120)


if __name__ == "__main__":
    sys.exit(main())
