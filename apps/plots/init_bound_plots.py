#!/usr/bin/env python3
"""Figure of quatfeat-init-bound (the paper's Test 2, Fig. 5).

  init_bound_plots.py <init_bound_samples.csv> <out.png>

Left: the vector-part errors v (eq. 30-31) of the kept samples as a 3D scatter inside the
unit sphere (eq. 36's bound). Right: |v|^2 against 1 - sin^2(phi) cos^2(theta) (eq. 36),
which must lie on the diagonal.

Needs numpy and matplotlib (python3 -m pip install numpy matplotlib).
"""
import csv
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(argv[1], newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.stderr.write(f"{argv[1]}: no samples\n")
        return 2
    v = np.array([[float(r["v_x"]), float(r["v_y"]), float(r["v_z"])] for r in rows])
    u = np.array([[float(r["u_x"]), float(r["u_y"]), float(r["u_z"])] for r in rows])
    u0 = np.array([[float(r["u0_x"]), float(r["u0_y"]), float(r["u0_z"])] for r in rows])
    phi = np.array([float(r["phi"]) for r in rows])
    bound = 1.0 - np.sin(phi) ** 2 * np.sum(u * u0, axis=1) ** 2

    fig = plt.figure(figsize=(10.5, 4.8))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    a, b = np.mgrid[0:2 * np.pi:40j, 0:np.pi:20j]
    ax.plot_wireframe(np.cos(a) * np.sin(b), np.sin(a) * np.sin(b), np.cos(b), color="0.75", lw=0.4)
    sc = ax.scatter(v[:, 0], v[:, 1], v[:, 2], s=10, c=np.linalg.norm(v, axis=1), cmap="viridis", vmin=0, vmax=1,
                    depthshade=False)
    fig.colorbar(sc, ax=ax, shrink=0.6, pad=0.12, label="$|\\tilde v|$")
    ax.set_xlim(-1, 1)
    ax.set_ylim(-1, 1)
    ax.set_zlim(-1, 1)
    ax.set_box_aspect((1, 1, 1))
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_ticks([-1, 0, 1])
    ax.set_xlabel("$\\tilde v_x$")
    ax.set_ylabel("$\\tilde v_y$")
    ax.set_zlabel("$\\tilde v_z$")
    ax.set_title(f"{len(v)} initial errors inside the unit sphere\n(max |v| = {np.linalg.norm(v, axis=1).max():.4f})",
                 fontsize=9)

    ax2 = fig.add_subplot(1, 2, 2)
    ax2.plot([0, 1], [0, 1], "k-", lw=0.8)
    ax2.scatter(bound, np.sum(v * v, axis=1), s=8)
    ax2.set_xlabel("$1 - \\sin^2\\phi \\cos^2\\theta$ (eq. 36)")
    ax2.set_ylabel("$|\\tilde v|^2$")
    ax2.set_xlim(0, 1.02)
    ax2.set_ylim(0, 1.02)
    ax2.set_aspect("equal")
    ax2.grid(True, lw=0.3)
    ax2.set_title("eq. 36 sample by sample", fontsize=9)
    fig.suptitle("Test 2 (Fig. 5): error of f0 = [u0; 0] without prior information", fontsize=10)
    fig.tight_layout()
    fig.savefig(argv[2], dpi=110)
    print(f"wrote {argv[2]}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
