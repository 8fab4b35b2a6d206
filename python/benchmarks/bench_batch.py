#!/usr/bin/env python3
"""Times quatfeat.batch.boxplus against the same operation in vectorized numpy, and (with
--cli) quatfeat.bundle_adjust against the quatfeat-bundle-adjust app on the same problem.

Usage: python bench_batch.py [--n 1000000] [--repeat 5]
                             [--cli <build>/apps/bundle_adjust/quatfeat-bundle-adjust]
                             [--bal data/bal/problem-49-7776-pre.txt.bz2] [--ba-repeat 3]
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import quatfeat

ROOT = pathlib.Path(__file__).resolve().parents[2]


def numpy_boxplus(F, D):
    """Exp(D) (x)JPL F row-wise, with the same one-step renormalization as the C++."""
    t = np.sqrt(np.einsum("ij,ij->i", D, D))
    with np.errstate(invalid="ignore", divide="ignore"):
        s = np.where(t > 0, np.sin(t) / t, 1.0)
    ev = D * s[:, None]  # Exp(d) = [sin|d| d/|d|; cos|d|]
    ew = np.cos(t)
    fv, fw = F[:, :3], F[:, 3]
    # p (x)JPL q = [p_w q_v + q_w p_v - p_v x q_v; p_w q_w - p_v . q_v], p = Exp(d), q = f
    rv = ew[:, None] * fv + fw[:, None] * ev - np.cross(ev, fv)
    rw = ew * fw - np.einsum("ij,ij->i", ev, fv)
    k = (3.0 - (np.einsum("ij,ij->i", rv, rv) + rw * rw)) / 2.0
    return np.column_stack([rv * k[:, None], rw * k])


def best_of(repeat, fn):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), out


def bench_boxplus(n, repeat):
    rng = np.random.default_rng(1)
    F = rng.normal(size=(n, 4))
    F /= np.linalg.norm(F, axis=1, keepdims=True)
    D = rng.normal(scale=0.1, size=(n, 3))
    t_qf, out_qf = best_of(repeat, lambda: quatfeat.batch.boxplus(F, D))
    t_np, out_np = best_of(repeat, lambda: numpy_boxplus(F, D))
    diff = float(np.max(np.abs(out_qf - out_np)))
    print(f"boxplus, {n} features (best of {repeat}):")
    print(f"  quatfeat.batch.boxplus  {t_qf * 1e3:9.2f} ms")
    print(f"  vectorized numpy        {t_np * 1e3:9.2f} ms")
    print(f"  ratio numpy / quatfeat  {t_np / t_qf:9.2f}x   (max |difference| {diff:.1e})")


def bench_bundle_adjust(cli, bal, repeat):
    """Alternates the app and the binding repeat times each; medians of solve_seconds (the
    JSON's, Ceres' solve alone) and of the wall time of the whole call."""
    cli_solve, py_solve, cli_wall, py_wall = [], [], [], []
    cli_report = py_report = None
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "cli.json")
        for _ in range(repeat):
            t0 = time.perf_counter()
            subprocess.run([cli, "--bal", str(bal), "--json", out, "--quiet"], check=True,
                           stdout=subprocess.DEVNULL)
            cli_wall.append(time.perf_counter() - t0)
            with open(out) as f:
                cli_report = json.load(f)
            cli_solve.append(cli_report["solve_seconds"])
            t0 = time.perf_counter()
            py_report = quatfeat.bundle_adjust(str(bal))
            py_wall.append(time.perf_counter() - t0)
            py_solve.append(py_report["solve_seconds"])
    med = statistics.median
    print(f"bundle_adjust, {bal.name} (median of {repeat} alternating runs):")
    print(f"  solve_seconds  CLI {med(cli_solve):8.3f} s   Python {med(py_solve):8.3f} s   "
          f"Python/CLI {med(py_solve) / med(cli_solve):6.3f}")
    print(f"  wall           CLI {med(cli_wall):8.3f} s   Python {med(py_wall):8.3f} s   "
          f"Python/CLI {med(py_wall) / med(cli_wall):6.3f}")
    differ = sorted(k for k in cli_report if cli_report[k] != py_report.get(k))
    print(f"  report keys: {len(cli_report)} (CLI), {len(py_report)} (Python); "
          f"values that differ: {', '.join(differ) or 'none'}")


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--cli", help="the quatfeat-bundle-adjust binary (omit to skip the BA timing)")
    ap.add_argument("--bal", default=str(ROOT / "data" / "bal" / "problem-49-7776-pre.txt.bz2"))
    ap.add_argument("--ba-repeat", type=int, default=3)
    args = ap.parse_args()
    bench_boxplus(args.n, args.repeat)
    if args.cli:
        if not hasattr(quatfeat, "bundle_adjust"):
            sys.exit("this quatfeat was built without Ceres: no bundle_adjust")
        bench_bundle_adjust(args.cli, pathlib.Path(args.bal), args.ba_repeat)


if __name__ == "__main__":
    main()
