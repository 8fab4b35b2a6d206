#!/usr/bin/env python3
"""Convergence of quatfeat-bundle-adjust runs: cost and gradient norm against iteration and
against solve time, from one or more per-iteration traces (the app's --csv).

    bundle_adjust_plots.py --out ba.png --trace q.csv --label quaternion \
                           [--trace c.csv --label cartesian ...]
"""
import argparse
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def read_trace(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"{path}: no iterations in the trace")
    cols = {k: [float(r[k]) for r in rows] for k in ("iteration", "cost", "gradient_max_norm",
                                                     "cumulative_seconds")}
    return cols


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="PNG to write")
    parser.add_argument("--trace", action="append", required=True, help="trace CSV")
    parser.add_argument("--label", action="append", default=[], help="label of each trace")
    args = parser.parse_args()
    labels = args.label + [None] * (len(args.trace) - len(args.label))

    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    for path, label in zip(args.trace, labels):
        t = read_trace(path)
        name = label or path
        axes[0].semilogy(t["iteration"], t["cost"], marker=".", label=name)
        axes[1].semilogy(t["iteration"], t["gradient_max_norm"], marker=".", label=name)
        axes[2].semilogy(t["cumulative_seconds"], t["cost"], marker=".", label=name)
    axes[0].set(xlabel="iteration", ylabel="cost", title="cost")
    axes[1].set(xlabel="iteration", ylabel="max |gradient|", title="gradient")
    axes[2].set(xlabel="solve time [s]", ylabel="cost", title="cost against time")
    for ax in axes:
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
    fig.suptitle("quatfeat-bundle-adjust: convergence")
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
