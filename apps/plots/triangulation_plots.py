#!/usr/bin/env python3
"""Figures of quatfeat-triangulation (the paper's Test 1).

  triangulation_plots.py fig4  <trials.csv> <out_dir>   -> out_dir/fig4_native_errors.png
  triangulation_plots.py sweep <sweep_cells.csv> <out_dir> -> out_dir/sweep_heatmap.png

fig4: the paper's Fig. 4. For every (depth, parameterization) two 2D cross sections of the
native error (e0 against e2, e1 against e2): converged trials as dots, the others as red
crosses, the 3-sigma ellipse of the mean predicted covariance (eq. 39, solid) and of the
sample covariance of the errors (dashed). Where the two ellipses agree the estimator is
consistent.
sweep: converged fraction, native ANEES / 3 and Cartesian-converted ANEES / 3 over
depth/baseline ratio and noise, one column per parameterization; cells whose ANEES is outside
its 95% band are crossed.

Needs numpy and matplotlib (python3 -m pip install numpy matplotlib).
"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

ORDER = ["cartesian", "inverse_depth", "quaternion", "sphere"]


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def ellipse_xy(cov2, scale=3.0, n=200):
    """Points of the ellipse x^T cov2^-1 x = scale^2."""
    w, v = np.linalg.eigh(cov2)
    w = np.clip(w, 0.0, None)
    t = np.linspace(0.0, 2.0 * math.pi, n)
    circle = np.stack([np.cos(t), np.sin(t)])
    return (v @ (scale * np.sqrt(w)[:, None] * circle))


def covariance_of(row):
    p = [float(row[k]) for k in ("P00", "P01", "P02", "P11", "P12", "P22")]
    return np.array([[p[0], p[1], p[2]], [p[1], p[3], p[4]], [p[2], p[4], p[5]]])


def fig4(trials_csv, out_dir):
    rows = read_rows(trials_csv)
    depths = sorted({float(r["depth"]) for r in rows})
    params = [p for p in ORDER if any(r["parameterization"] == p for r in rows)]
    pairs = [(0, 2), (1, 2)]
    fig, axes = plt.subplots(len(params), 2 * len(depths), figsize=(3.0 * 2 * len(depths), 2.9 * len(params)),
                             squeeze=False)
    for pi, param in enumerate(params):
        for di, depth in enumerate(depths):
            cell = [r for r in rows if r["parameterization"] == param and float(r["depth"]) == depth]
            e = np.array([[float(r["e0"]), float(r["e1"]), float(r["e2"])] for r in cell])
            conv = np.array([r["converged"] == "1" for r in cell])
            covs = [covariance_of(r) for r in cell]
            covs = [c for c in covs if np.all(np.isfinite(c))]
            mean_cov = np.mean(covs, axis=0) if covs else None
            finite = np.all(np.isfinite(e), axis=1)
            sample_cov = np.cov(e[finite].T) if finite.sum() > 3 else None
            sample_mean = e[finite].mean(axis=0) if finite.any() else None
            for k, (a, b) in enumerate(pairs):
                ax = axes[pi][2 * di + k]
                ax.scatter(e[conv, a], e[conv, b], s=3, c="tab:blue", alpha=0.5, linewidths=0,
                           label="converged")
                if (~conv).any():
                    ax.scatter(e[~conv, a], e[~conv, b], s=8, c="tab:red", marker="x", linewidths=0.6,
                               label="not converged")
                idx = [a, b]
                if mean_cov is not None:
                    xy = ellipse_xy(mean_cov[np.ix_(idx, idx)])
                    ax.plot(xy[0], xy[1], "k-", lw=1.0, label="3$\\sigma$ predicted (eq. 39)")
                if sample_cov is not None:
                    xy = ellipse_xy(sample_cov[np.ix_(idx, idx)]) + sample_mean[idx][:, None]
                    ax.plot(xy[0], xy[1], "--", color="tab:orange", lw=1.0, label="3$\\sigma$ sample (about its mean)")
                n_conv = int(conv.sum())
                ax.set_title(f"{param}, d={depth:g} ({n_conv}/{len(cell)} conv.)", fontsize=8)
                ax.set_xlabel(f"native error e{a}", fontsize=7)
                ax.set_ylabel(f"native error e{b}", fontsize=7)
                ax.tick_params(labelsize=6)
                ax.ticklabel_format(style="sci", scilimits=(-2, 3))
                ax.xaxis.get_offset_text().set_fontsize(6)
                ax.yaxis.get_offset_text().set_fontsize(6)
                ax.grid(True, lw=0.3)
    handles, labels = axes[0][0].get_legend_handles_labels()
    for row in axes:
        for ax in row:
            h, lab = ax.get_legend_handles_labels()
            for hh, ll in zip(h, lab):
                if ll not in labels:
                    handles.append(hh)
                    labels.append(ll)
    fig.suptitle("Test 1: native errors and 3$\\sigma$ bounds (2D cross sections)", y=0.995, fontsize=10)
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 0.975), ncol=4, fontsize=8,
               markerscale=3)
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    out = os.path.join(out_dir, "fig4_native_errors.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def anees_image(ax, values, bad):
    """ANEES / 3 on a log colour scale centred on 1, with inconsistent cells crossed."""
    shown = np.where(np.isfinite(values) & (values > 0), values, np.nan)
    im = ax.imshow(np.clip(shown, 1e-2, 1e2), origin="lower", aspect="auto", cmap="RdBu_r",
                   norm=LogNorm(vmin=1e-2, vmax=1e2))
    yi, xi = np.nonzero(bad)
    ax.scatter(xi, yi, marker="x", c="k", s=18, linewidths=0.8)
    return im


def sweep(cells_csv, out_dir):
    rows = read_rows(cells_csv)
    params = [p for p in ORDER if any(r["parameterization"] == p for r in rows)]
    ratios = sorted({float(r["ratio"]) for r in rows})
    noises = sorted({float(r["noise"]) for r in rows})
    fig, axes = plt.subplots(3, len(params), figsize=(3.6 * len(params), 9.3), squeeze=False)
    for pi, param in enumerate(params):
        conv = np.full((len(noises), len(ratios)), np.nan)
        anees = {"native": np.full_like(conv, np.nan), "Cartesian": np.full_like(conv, np.nan)}
        bad = {k: np.zeros_like(conv, dtype=bool) for k in anees}
        for r in rows:
            if r["parameterization"] != param:
                continue
            i = noises.index(float(r["noise"]))
            j = ratios.index(float(r["ratio"]))
            conv[i, j] = float(r["converged_fraction"])
            anees["native"][i, j] = float(r["anees"]) / 3.0
            anees["Cartesian"][i, j] = float(r["anees_cartesian"]) / 3.0
            bad["native"][i, j] = r["consistent"] != "1"
            bad["Cartesian"][i, j] = r["consistent_cartesian"] != "1"
        x = np.arange(len(ratios))
        y = np.arange(len(noises))
        ax = axes[0][pi]
        im0 = ax.imshow(conv, origin="lower", aspect="auto", cmap="viridis", vmin=0.0, vmax=1.0)
        ax.set_title(f"{param}: converged fraction", fontsize=9)
        images = []
        for row, what in ((1, "native"), (2, "Cartesian")):
            a = axes[row][pi]
            images.append(anees_image(a, anees[what], bad[what]))
            a.set_title(f"{param}: {what} ANEES / 3\n(x: outside 95% band)", fontsize=8)
        ax2, ax3 = axes[1][pi], axes[2][pi]
        im1, im2 = images
        for a in (ax, ax2, ax3):
            a.set_xticks(x)
            a.set_xticklabels([f"{v:.0e}".replace("e+0", "e").replace("e-0", "e-") for v in ratios],
                              rotation=90, fontsize=6)
            a.set_yticks(y)
            a.set_yticklabels([f"{v:g}" for v in noises], fontsize=7)
            a.set_xlabel("depth / baseline", fontsize=8)
            a.set_ylabel("noise $\\sigma$", fontsize=8)
        fig.colorbar(im0, ax=ax, fraction=0.046)
        fig.colorbar(im1, ax=ax2, fraction=0.046)
        fig.colorbar(im2, ax=ax3, fraction=0.046)
    fig.suptitle("Test 1 sweep: where each parameterization stops converging / being consistent", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 0.96))
    out = os.path.join(out_dir, "sweep_heatmap.png")
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


def main(argv):
    if len(argv) != 4 or argv[1] not in ("fig4", "sweep"):
        sys.stderr.write(__doc__)
        return 2
    os.makedirs(argv[3], exist_ok=True)
    if argv[1] == "fig4":
        fig4(argv[2], argv[3])
    else:
        sweep(argv[2], argv[3])
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
