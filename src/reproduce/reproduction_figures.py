"""Figures of `demlab reproduce` from the CSV tables it writes (run with Debian's python3 +
matplotlib): reproduction_figures.py CSV_DIR FIG_DIR PREFIX. Writes PNG and SVG of
  PREFIX-series-ii.*     sigma21/p0 against gamma (Series II, mean +- standard error)
  PREFIX-series-iii.*    averaged Series III curves per gamma''/gamma bin (gamma' ~ 0)
  PREFIX-small-strain.*  G' against gamma''/gamma with the fit G0 + B2 gamma''/gamma
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path):
    with open(path, newline="") as f:
        return [{k: float(v) if v != "" else math.nan for k, v in r.items()} for r in csv.DictReader(f)]


def save(fig, fig_dir, name):
    for ext in ("png", "svg"):
        fig.savefig(os.path.join(fig_dir, f"{name}.{ext}"), dpi=150, bbox_inches="tight")
    plt.close(fig)


def series_ii(ax, data, label="Series II (uniform)"):
    g = [100 * r["gamma"] for r in data]
    m = [r["sigma21_mean"] for r in data]
    s = [r["sigma21_se"] for r in data]
    ax.plot(g, m, "k-", label=label)
    ax.fill_between(g, [a - b for a, b in zip(m, s)], [a + b for a, b in zip(m, s)], color="0.8")


def main(csv_dir, fig_dir, prefix):
    os.makedirs(fig_dir, exist_ok=True)
    ii = rows(os.path.join(csv_dir, "series_ii.csv"))
    fig, ax = plt.subplots(figsize=(5, 3.5))
    series_ii(ax, ii)
    ax.set_xlabel("shear strain γ (%)")
    ax.set_ylabel("σ21 / p0")
    ax.set_title("Series II: constrained uniform shear")
    save(fig, fig_dir, f"{prefix}-series-ii")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    bins = {}
    for r in rows(os.path.join(csv_dir, "series_iii_bins.csv")):
        if r["ratio_p_lo"] == 0.0:
            bins.setdefault((r["ratio_pp_lo"], r["ratio_pp_hi"], r["samples"]), []).append(r)
    gmax = max([r["gamma"] for b in bins.values() for r in b] or [0.0])
    series_ii(ax, [r for r in ii if r["gamma"] <= gmax * 1.0001], "Series II, γ''/γ = 0")
    for (lo, hi, n), data in sorted(bins.items(), reverse=True):
        g = [100 * r["gamma"] for r in data]
        ax.errorbar(g, [r["sigma21_mean"] for r in data], yerr=[r["sigma21_se"] for r in data],
                    capsize=2, label=f"γ''D50²/γ ∈ [{lo:.3g}, {hi:.3g}), {int(n)} samples")
    ax.set_xlabel("shear strain γ (%)")
    ax.set_ylabel("σ21 / p0")
    ax.set_title("Series III, |γ'D50/γ| < 0.1 (mean ± s.e.)")
    ax.legend(fontsize=6)
    save(fig, fig_dir, f"{prefix}-series-iii")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    pts = [r for r in rows(os.path.join(csv_dir, "small_strain_moduli.csv")) if math.isfinite(r["G"])]
    ax.errorbar([r["ratio_pp"] for r in pts], [r["G"] for r in pts], yerr=[r["G_se"] for r in pts],
                fmt="o", capsize=3, label="measured G' (mean ± s.e.)")
    for r in pts:
        ax.annotate(f"n={int(r['n'])}", (r["ratio_pp"], r["G"]), fontsize=6, xytext=(3, 3),
                    textcoords="offset points")
    fit = rows(os.path.join(csv_dir, "small_strain_fit.csv"))
    if fit and pts:
        f = fit[0]
        xs = [min(r["ratio_pp"] for r in pts), 0.0]
        ax.plot(xs, [f["G0"] + f["B2"] * x for x in xs], "r-",
                label=f"fit G0 = {f['G0']:.0f} ± {f['G0_se']:.0f}, B2 = {f['B2']:.0f} ± {f['B2_se']:.0f}")
    xs = [min([r["ratio_pp"] for r in pts] or [-0.14]), 0.0]
    ax.plot(xs, [183 + 65 * x for x in xs], "b--", label="paper: G0 ≈ 183, B2 = 50–80")
    ax.set_xlabel("γ''D50² / γ")
    ax.set_ylabel("G' / p0")
    ax.set_title("Small-strain modulus against the second gradient")
    ax.legend(fontsize=6)
    save(fig, fig_dir, f"{prefix}-small-strain")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
