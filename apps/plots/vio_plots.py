#!/usr/bin/env python3
"""Fig. 6 of the paper from quatfeat-vio's output folder: trajectories (truth and estimates,
top view), position RMSE over runs against time, position ANEES against time with the 95%
chi-square band, per filter.

Usage: vio_plots.py OUT_DIR [FILTER ...]   (writes OUT_DIR/fig6_vio.png)
"""
import csv
import glob
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DEFAULT_FILTERS = ["inverse_depth", "quaternion_camera", "quaternion_global"]
COLORS = {"inverse_depth": "tab:blue", "quaternion_camera": "tab:orange",
          "quaternion_global": "tab:green"}


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0]} if rows else {}


def read_tum(path):
    xs, ys = [], []
    with open(path) as f:
        for line in f:
            parts = line.split()
            if len(parts) == 8:
                xs.append(float(parts[1]))
                ys.append(float(parts[2]))
    return xs, ys


def main():
    if len(sys.argv) < 2:
        print(__doc__, file=sys.stderr)
        return 2
    out = sys.argv[1]
    filters = sys.argv[2:] or DEFAULT_FILTERS
    runs = sorted(glob.glob(os.path.join(out, "run_*")),
                  key=lambda p: int(p.rsplit("_", 1)[1]))
    fig = plt.figure(figsize=(13, 7.5))
    ax_traj = fig.add_subplot(1, 2, 1)
    ax_rmse = fig.add_subplot(2, 2, 2)
    ax_nees = fig.add_subplot(2, 2, 4)

    for k, run in enumerate(runs):
        gx, gy = read_tum(os.path.join(run, "groundtruth.tum"))
        ax_traj.plot(gx, gy, "k-", lw=1.2, label="truth" if k == 0 else None)
        for name in filters:
            path = os.path.join(run, name + ".tum")
            if os.path.exists(path):
                ex, ey = read_tum(path)
                ax_traj.plot(ex, ey, "--", lw=0.8, color=COLORS.get(name),
                             label=name if k == 0 else None)
    ax_traj.set_xlabel("x [m]")
    ax_traj.set_ylabel("y [m]")
    ax_traj.set_title(f"trajectories, top view ({len(runs)} runs)")
    ax_traj.set_aspect("equal", adjustable="datalim")
    ax_traj.legend(fontsize=8)

    band = None
    for name in filters:
        path = os.path.join(out, name + "_series.csv")
        if not os.path.exists(path):
            continue
        s = read_csv(path)
        ax_rmse.plot(s["t"], s["rmse_p"], color=COLORS.get(name), label=name)
        ax_nees.plot(s["t"], s["anees_p"], color=COLORS.get(name), lw=0.8, label=name)
        band = (s["band_lo"][0], s["band_hi"][0], s["t"])
    ax_rmse.set_ylabel("position RMSE [m]")
    ax_rmse.set_title("position RMSE over runs")
    ax_rmse.legend(fontsize=8)
    if band is not None:
        lo, hi, t = band
        ax_nees.fill_between([t[0], t[-1]], lo, hi, color="0.85", label="95% band")
    ax_nees.set_yscale("log")
    ax_nees.set_xlabel("t [s]")
    ax_nees.set_ylabel("position ANEES (3 dof)")
    ax_nees.set_title("position NEES averaged over runs")
    ax_nees.legend(fontsize=8)
    fig.tight_layout()
    path = os.path.join(out, "fig6_vio.png")
    fig.savefig(path, dpi=120)
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
