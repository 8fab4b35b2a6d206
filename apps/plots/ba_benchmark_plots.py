#!/usr/bin/env python3
"""Convergence of quatfeat-ba-benchmark: per problem and mode the success fraction of every
point parameterization, grouped by depth perturbation, and its final costs against the
reference, from the app's --json.

    ba_benchmark_plots.py --json results.json --out benchmark.png
"""
import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", required=True, help="the app's --json output")
    parser.add_argument("--out", required=True, help="PNG to write")
    args = parser.parse_args()
    with open(args.json) as f:
        data = json.load(f)
    cells = data["results"]
    if not cells:
        sys.exit(f"{args.json}: no results")

    points = data["points"]
    depths = data["perturb_depth"]
    # One column per mode; per problem a row of success fractions and a row of cost errors.
    problems = list(dict.fromkeys(r["bal"] for r in data["references"]))
    modes = list(dict.fromkeys(r["mode"] for r in data["references"]))
    panels = [(r["bal"], r["mode"]) for r in data["references"]]
    colours = {p: plt.get_cmap("tab10")(i) for i, p in enumerate(points)}
    width = 0.8 / len(points)
    floor = 1e-9  # relative errors below it are drawn on it

    fig, axes = plt.subplots(2 * len(problems), len(modes),
                             figsize=(6.5 * len(modes), 3.6 * 2 * len(problems)), squeeze=False)
    for bal, mode in panels:
        row, col = 2 * problems.index(bal), modes.index(mode)
        top, bottom = axes[row][col], axes[row + 1][col]
        for i, p in enumerate(points):
            by_depth = {c["perturb_depth"]: c for c in cells
                        if c["bal"] == bal and c["mode"] == mode and c["points"] == p}
            xs = [k + (i - (len(points) - 1) / 2) * width for k in range(len(depths))]
            bars = top.bar(xs, [by_depth[k]["success_fraction"] for k in depths], width,
                           color=colours[p], label=p)
            # The counts, so that a cell with no success still shows.
            top.bar_label(bars, labels=[f"{by_depth[k]['successes']}/{by_depth[k]['runs']}"
                                        for k in depths], fontsize="x-small")
            for x, k in zip(xs, depths):
                c = by_depth[k]
                # No reference, or one of 0 (an exact fit): no ratio to draw. A cost that
                # was not finite is null in the JSON.
                ref = c["reference_cost"]
                if ref is None or not ref > 0:
                    continue
                errors = [max(abs(v / ref - 1.0), floor) for v in c["final_costs"]
                          if v is not None]
                bottom.scatter([x] * len(errors), errors, s=16, color=colours[p], alpha=0.6)
        title = f"{os.path.basename(bal)}: {mode}"
        top.set(title=title, ylabel="success fraction", ylim=(0, 1.3), yticks=[0, 0.5, 1],
                xticks=range(len(depths)), xticklabels=[f"K = {k:g}" for k in depths])
        bottom.set(ylabel="|final cost / reference - 1|", xticks=range(len(depths)),
                   xticklabels=[f"K = {k:g}" for k in depths])
        reference = next(r for r in data["references"] if r["bal"] == bal and r["mode"] == mode)
        if reference["reference_cost"] is None:
            bottom.text(0.5, 0.5, "no reference: every solution\n"
                        "moved a point to the other side of its camera",
                        ha="center", va="center", transform=bottom.transAxes)
        elif not reference["reference_cost"] > 0:
            bottom.text(0.5, 0.5, f"reference {reference['reference_points']}: cost 0,\n"
                        "no cost ratios to draw",
                        ha="center", va="center", transform=bottom.transAxes)
        else:
            bottom.set_yscale("log")
            bottom.set_ylim(floor / 3, max(10 * data["success_tolerance"],
                                           3 * bottom.get_ylim()[1]))
            bottom.axhline(data["success_tolerance"], color="black", linewidth=0.8,
                           linestyle="--", label="success tolerance")
            bottom.legend(fontsize="x-small", loc="upper right")
            bottom.set_title(f"reference {reference['reference_points']}: "
                             f"{reference['reference_cost']:.7g}; every run, "
                             f"{floor:g} = at or below", fontsize="small")
        top.grid(True, axis="y", alpha=0.3)
        bottom.grid(True, which="both", axis="y", alpha=0.3)
        top.legend(fontsize="small", loc="upper center", ncol=len(points))
    # The solver's switches (absent from files written before the app had them).
    switches = "".join(f", {name} {'on' if data[key] else 'off'}"
                       for name, key in (("structure-first", "structure_first"),
                                         ("bring-in-front", "bring_in_front"),
                                         ("repair", "repair"),
                                         ("hold-at-infinity", "hold_at_infinity"),
                                         ("keep-in-front", "keep_in_front"))
                       if key in data)
    loss = f", loss {data['loss']}" if "loss" in data else ""
    fig.suptitle(f"quatfeat-ba-benchmark: {data['seeds']} seed(s), "
                 f"{data['max_iterations']} iterations, cheirality {data['cheirality']}"
                 f"{switches}{loss}\nsuccess: within {data['success_tolerance']:g} (relative) of "
                 f"the reference, or {data.get('success_floor', 0):g} px^2, no observation "
                 f"turned behind its camera")
    fig.tight_layout(rect=(0, 0, 1, 0.97))
    fig.savefig(args.out, dpi=110)


if __name__ == "__main__":
    main()
