"""Figures of `demlab reproduce` from the CSV tables it writes (run with Debian's python3 +
matplotlib): reproduction_figures.py CSV_DIR FIG_DIR PREFIX. Writes PNG and SVG of
  PREFIX-series-ii.*     sigma21/p0 against gamma (Series II, mean +- standard error)
  PREFIX-series-iii.*    averaged Series III curves per gamma''/gamma bin (gamma' ~ 0)
  PREFIX-small-strain.*  G' against gamma''/gamma with the fit G0 + B2 gamma''/gamma
  PREFIX-sigma21-plane.* contours of sigma21/p0 over the gamma-|gamma'| plane (smallest n)
  PREFIX-rotations.*     median particle rotation against the mean-field rotation -gamma/2
  PREFIX-strengths.*     local strengths at 1 % against 4 % strain (deviations from group means)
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

    fig, ax = plt.subplots(figsize=(5, 3.5))
    pts = rows(os.path.join(csv_dir, "sigma21_plane.csv"))
    if len(pts) >= 3 and len({r["gamma_p"] for r in pts}) > 1:
        # Bin means on a 12 x 10 grid (each sample is one slice of ~30-80 particles: noisy),
        # contoured where a bin has points.
        import numpy as np
        g = np.array([100 * r["gamma"] for r in pts])
        gp = np.array([100 * r["gamma_p"] for r in pts])
        sig = np.array([r["sigma21"] for r in pts])
        ge, pe = np.linspace(0, g.max(), 13), np.linspace(0, gp.max(), 11)
        total, _, _ = np.histogram2d(g, gp, bins=[ge, pe], weights=sig)
        count, _, _ = np.histogram2d(g, gp, bins=[ge, pe])
        mean = np.ma.masked_where(count == 0, total / np.maximum(count, 1))
        c = ax.contourf(0.5 * (ge[1:] + ge[:-1]), 0.5 * (pe[1:] + pe[:-1]), mean.T, levels=10,
                        cmap="viridis")
        fig.colorbar(c, ax=ax, label="σ21 / p0 (bin mean)")
        ax.set_title(f"Series III, n = {int(pts[0]['n'])}: σ21/p0 over γ and |γ'|")
    else:
        ax.text(0.5, 0.5, "too few samples", ha="center", transform=ax.transAxes)
    ax.set_xlabel("shear strain γ (%)")
    ax.set_ylabel("|γ'| D50 (%)")
    save(fig, fig_dir, f"{prefix}-sigma21-plane")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    rot = rows(os.path.join(csv_dir, "rotations.csv"))
    if rot:
        f = [r["mean_field_rotation"] for r in rot]
        ax.plot(f, [r["rotation_mean"] for r in rot], "o", markersize=3, label="slice means at 0.99 γmax, rattlers excluded")
        lim = [min(f), max(f)]
        ax.plot(lim, lim, "k--", label="mean rotation = −γ/2")
        ax.set_title(f"Series III, n = {int(rot[0]['n'])}: particle rotations")
        ax.legend(fontsize=6)
    ax.set_xlabel("mean-field rotation −γ/2 (rad)")
    ax.set_ylabel("median particle rotation θ (rad)")
    save(fig, fig_dir, f"{prefix}-rotations")

    fig, ax = plt.subplots(figsize=(5, 3.5))
    st = rows(os.path.join(csv_dir, "strengths.csv"))
    if st:
        ax.plot([r["deviation_1"] for r in st], [r["deviation_4"] for r in st], "o", markersize=3)
        ax.axhline(0, color="0.7", lw=0.5)
        ax.axvline(0, color="0.7", lw=0.5)
        ax.set_title(f"Series III: local strengths of {len(st)} slices")
    ax.set_xlabel("σ21/p0 at γ = 1 % less its group's mean")
    ax.set_ylabel("σ21/p0 at γ = 4 % less its group's mean")
    save(fig, fig_dir, f"{prefix}-strengths")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2], sys.argv[3])
