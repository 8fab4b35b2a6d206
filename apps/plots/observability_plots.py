#!/usr/bin/env python3
"""Figure of quatfeat-observability: what each VIO filter believes about the unobservable yaw.

  observability_plots.py <observability.json> <out.png> [threshold]

Top: the 1 sigma of the global yaw the filter holds, against time, one colour per filter,
the observability-constrained linearization solid and the standard one dashed (it may fall
back after the turn-on gyro bias is learnt, never below its start: no measurement sees yaw).
Second: the yaw sigma with the rest of the state known, 1 / sqrt(u^T P^-1 u) at each prior
(an ideal filter's never decreases). Third and bottom: per window
of the local observability matrix, the 4th and 5th smallest singular values over the
largest (columns scaled by their prior 1 sigma); with a nullspace of dimension 4 the 4th
smallest is at rounding level and the 5th above the rank threshold (the grey line).
A singular value of exactly 0 is drawn on the bottom edge.

Needs matplotlib (python3 -m pip install matplotlib).
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

STYLE = {"oc": "-", "standard": "--"}
FLOOR = 1e-18


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    with open(sys.argv[1]) as f:
        doc = json.load(f)
    threshold = float(sys.argv[3]) if len(sys.argv) == 4 else doc["config"]["threshold"]
    filters = []
    for r in doc["results"]:
        if r["filter"] not in filters:
            filters.append(r["filter"])
    colour = {name: f"C{i}" for i, name in enumerate(filters)}
    fig, axes = plt.subplots(4, 1, figsize=(9, 12), sharex=True,
                             gridspec_kw={"height_ratios": [2, 1.5, 1, 1]})
    for r in doc["results"]:
        label = f'{r["filter"]} ({r["linearization"]})'
        style = STYLE[r["linearization"]]
        series = r["series"]
        axes[0].plot(series["t"], series["yaw_sigma_deg"], style, color=colour[r["filter"]],
                     label=label, linewidth=1.2)
        axes[1].plot(series["t"], series["yaw_information_sigma_deg"], style,
                     color=colour[r["filter"]], linewidth=1.2)
        t0 = [w["t0"] for w in r["windows"]]
        for ax, index in ((axes[2], 3), (axes[3], 4)):
            values = [max(w["smallest_singular_values"][index], FLOOR)
                      if len(w["smallest_singular_values"]) > index else None
                      for w in r["windows"]]
            ax.plot(t0, values, style, color=colour[r["filter"]], marker=".", markersize=3,
                    linewidth=0.8)
    axes[0].set_ylabel("yaw 1 sigma (deg)")
    axes[0].set_title(f'Yaw the filters believe they know ({doc["config"]["duration"]:.0f} s '
                      f'flight, seed {doc["config"]["seed"]})')
    axes[0].legend(fontsize=8, ncol=2)
    axes[0].grid(True, alpha=0.3)
    axes[1].set_ylabel("yaw 1 sigma, rest\nknown (deg)")
    axes[1].grid(True, alpha=0.3)
    for ax, name in ((axes[2], "4th"), (axes[3], "5th")):
        ax.set_yscale("log")
        ax.axhline(threshold, color="grey", linewidth=1)
        ax.set_ylabel(f"{name} smallest\nsigma / sigma_max")
        ax.grid(True, alpha=0.3)
    axes[3].set_xlabel(f'window start (s); windows of {doc["config"]["window"]} images')
    fig.tight_layout()
    fig.savefig(sys.argv[2], dpi=110)


if __name__ == "__main__":
    main()
