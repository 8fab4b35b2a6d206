#!/usr/bin/env python3
"""Formats the runs of summary.sh (JSON files in OUT_DIR) as the README's Markdown tables."""
import json
import os
import sys


def load(out, name):
    with open(os.path.join(out, name + ".json")) as f:
        return json.load(f)


def full_table(out):
    rows = [("cartesian (autodiff, the plain Ceres reference)", "full_cartesian_autodiff"),
            ("cartesian (analytic)", "full_cartesian_analytic"),
            ("quaternion (analytic)", "full_quaternion_analytic"),
            ("quaternion (autodiff)", "full_quaternion_autodiff"),
            ("sphere (analytic)", "full_sphere_analytic")]
    ref = load(out, "full_cartesian_autodiff")
    ref_an = load(out, "full_cartesian_analytic")
    lines = [
        f"Full bundle adjustment, problem-49-7776-pre.txt ({ref['num_cameras']} cameras, "
        f"{ref['num_points']} points, {ref['num_observations']} observations), "
        f"{ref['solver']}, {ref['threads']} thread(s), at most {ref['max_iterations']} iterations:",
        "",
        "| points | initial cost | final cost | RMS [px] | iterations | solve [s] | s/iteration "
        "| CPU s/iteration | CPU vs cartesian autodiff | CPU vs cartesian analytic | termination "
        "| obs. behind camera (final) | points that changed side |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for label, name in rows:
        r = load(out, name)
        lines.append(
            f"| {label} | {r['initial_cost']:.6e} | {r['final_cost']:.6e} | "
            f"{r['rms_reprojection_error']:.4f} | {r['iterations']} | {r['solve_seconds']:.3f} | "
            f"{r['seconds_per_iteration']:.4f} | {r['cpu_seconds_per_iteration']:.4f} | "
            f"{r['cpu_seconds_per_iteration'] / ref['cpu_seconds_per_iteration']:.2f}x | "
            f"{r['cpu_seconds_per_iteration'] / ref_an['cpu_seconds_per_iteration']:.2f}x | "
            f"{r['termination']} | {r['behind_camera_final']} | {r['points_changed_side']} |")
    lines += ["", "Full bundle adjustment from --perturb-depth 10 (cameras free; the unperturbed "
              "optimum is each model's own run from the file's start):", "",
              "| points | initial cost | final cost | unperturbed optimum | iterations | "
              "CPU s/iteration | termination | points that changed side |",
              "|---|---|---|---|---|---|---|---|"]
    for p in ("cartesian", "quaternion", "sphere"):
        r = load(out, f"full_k10_{p}")
        lines.append(
            f"| {p} | {r['initial_cost']:.4e} | {r['final_cost']:.6e} | "
            f"{r['reference_final_cost']:.6e} | {r['iterations']} | "
            f"{r['cpu_seconds_per_iteration']:.4f} | {r['termination']} | "
            f"{r['points_changed_side']} |")
    return lines


def structure_table(out):
    lines = [
        "Structure only (--fix-cameras) from --perturb-depth K: every point moved along the ray "
        "of its first camera to about K times its distance; 'back' is the share of points within "
        "1e-3 (relative to their depth) of the optimum reached from the unperturbed start, whose "
        "cost is given for reference:",
        "",
        "| K | points | solver | initial cost | final cost | unperturbed optimum | back | "
        "iterations (max) | solve [s] | termination |",
        "|---|---|---|---|---|---|---|---|---|---|"]
    for k in (10, 100):
        for solver, prefix in (("per-point", "structure"), ("joint", "structure_joint")):
            for p in ("cartesian", "quaternion", "sphere"):
                r = load(out, f"{prefix}_k{k}_{p}")
                lines.append(
                    f"| {k} | {p} | {solver} | {r['initial_cost']:.4e} | {r['final_cost']:.6e} | "
                    f"{r['reference_final_cost']:.6e} | "
                    f"{100.0 * r['points_at_reference_fraction']:.2f}% | {r['iterations']} | "
                    f"{r['solve_seconds']:.2f} | {r['termination']} |")
    return lines


def bench_table(out):
    with open(os.path.join(out, "benchmarks.json")) as f:
        data = json.load(f)
    cpu = {}
    for b in data["benchmarks"]:
        if b.get("aggregate_name") == "median":
            cpu[b["run_name"]] = b["cpu_time"]

    def m(op, manifold):
        return cpu[f"BM_Manifold<{manifold}, {op}>"]

    lines = ["Micro-benchmarks (median CPU time of 5 repetitions; ratio > 1: ours faster):", "",
             "| operation | FeatureQuaternionManifold [ns] | SphereManifold<4> [ns] | ratio | "
             "EigenQuaternionManifold [ns] | ratio |",
             "|---|---|---|---|---|---|"]
    for op, label in (("kPlus", "Plus"), ("kPlusJacobian", "PlusJacobian"), ("kMinus", "Minus"),
                      ("kMinusJacobian", "MinusJacobian")):
        q, s, e = m(op, "Quaternion"), m(op, "Sphere"), m(op, "EigenQuaternion")
        lines.append(f"| {label} | {q:.2f} | {s:.2f} | {s / q:.2f}x | {e:.2f} | {e / q:.2f}x |")
    lines += ["", "| cost evaluation (residual + Jacobians) | analytic [ns] | autodiff [ns] | "
              "autodiff / analytic |", "|---|---|---|---|"]
    for label, an, ad in (
            ("BAL, homogeneous point (quaternion, sphere)", "BM_BalCostHomogeneousAnalytic",
             "BM_BalCostHomogeneousAutodiff"),
            ("BAL, Cartesian point", "BM_BalCostCartesianAnalytic", "BM_BalCostCartesianAutodiff"),
            ("BAL, homogeneous, residual only", "BM_BalResidualHomogeneousAnalytic",
             "BM_BalResidualHomogeneousAutodiff"),
            ("posed camera, feature quaternion", "BM_FeatureCostAnalytic",
             "BM_FeatureCostAutodiff")):
        lines.append(f"| {label} | {cpu[an]:.1f} | {cpu[ad]:.1f} | {cpu[ad] / cpu[an]:.2f}x |")
    lines += ["", "| core operation | float [ns] | double [ns] |", "|---|---|---|"]
    for label, name in (("boxplus", "BM_Boxplus<{}>"),
                        ("transform", "BM_Transform<{}>/jacobians:0"),
                        ("transform + J_g_f, J_g_pose", "BM_Transform<{}>/jacobians:1"),
                        ("projectNormalized", "BM_ProjectNormalized<{}>/jacobians:0"),
                        ("projectNormalized + J_y_g", "BM_ProjectNormalized<{}>/jacobians:1")):
        lines.append(f"| {label} | {cpu[name.format('float')]:.2f} | "
                     f"{cpu[name.format('double')]:.2f} |")
    ctx = data.get("context", {})
    lines += ["", f"Machine: {ctx.get('num_cpus', '?')} CPUs at {ctx.get('mhz_per_cpu', '?')} MHz, "
              f"load average {ctx.get('load_avg', '?')} when measured."]
    return lines


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: summary.py OUT_DIR")
    out = sys.argv[1]
    lines = full_table(out) + [""] + structure_table(out) + [""] + bench_table(out)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
