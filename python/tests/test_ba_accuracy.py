"""python/benchmarks/ba_accuracy.py: the alignment and error metrics on cameras whose answer
is known, the scene's COLMAP model as pycolmap reads it, and one small run of main()."""

from __future__ import annotations

import importlib.util
import math
import pathlib
import sys

import numpy as np
import pytest

import pycolmap  # scripts/test-python.sh installs it: never skipped

ROOT = pathlib.Path(__file__).resolve().parents[2]
_spec = importlib.util.spec_from_file_location("ba_accuracy",
                                               ROOT / "python" / "benchmarks" / "ba_accuracy.py")
ba = importlib.util.module_from_spec(_spec)
sys.modules["ba_accuracy"] = ba  # its dataclasses look their module up
_spec.loader.exec_module(ba)


def _random_rotation(rng):
    return ba.rot_exp(rng.normal(size=3))


def _apply_inverse_similarity(s, Q, t, R_true, c_true):
    """Cameras of the world x_est = Q^T (x_true - t) / s: the estimate that the similarity
    (s, Q, t) maps exactly onto the truth."""
    R_est = R_true @ Q  # cam_from_world of the estimate: R_true (s Q x_est + t) + ...
    c_est = (c_true - t) @ Q / s
    return R_est, c_est


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_umeyama_recovers_a_known_similarity(seed):
    rng = np.random.default_rng(seed)
    src = rng.normal(size=(20, 3))
    Q = _random_rotation(rng)
    s, t = 3.7, rng.normal(size=3)
    dst = s * src @ Q.T + t
    s_hat, Q_hat, t_hat = ba.umeyama(src, dst)
    assert s_hat == pytest.approx(s, rel=1e-12)
    np.testing.assert_allclose(Q_hat, Q, atol=1e-12)
    np.testing.assert_allclose(t_hat, t, atol=1e-12)


@pytest.mark.parametrize("family", list(ba.FAMILIES))
def test_a_similar_copy_of_the_truth_has_no_error(family):
    scene = ba.make_scene(family, 7, cameras=8, points=60)
    rng = np.random.default_rng(3)
    s, Q, t = 0.25, _random_rotation(rng), np.array([4.0, -2.0, 9.0])
    R_est, c_est = _apply_inverse_similarity(s, Q, t, scene.R_true, scene.centres_true)
    err = ba.camera_errors(R_est, c_est, scene.R_true, scene.centres_true)
    assert err["rotation_error_deg"] < 1e-9
    assert err["rotation_error_umeyama_deg"] < 1e-6
    assert err["position_error_rel"] < 1e-12
    assert err["alignment_scale"] == pytest.approx(s, rel=1e-12)  # x_true = s Q x_est + t


def test_errors_of_known_perturbations():
    """Every camera turned by 0.3 degrees about its own axis: mean rotation error 0.3 degrees
    when the world rotation is fitted to the rotations; a centre moved by d: RMS d / sqrt(n)."""
    rng = np.random.default_rng(5)
    n = 6
    R_true = np.array([_random_rotation(rng) for _ in range(n)])
    c_true = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    # Alternating axes +x, -x, +y, -y, ... keep the rotations' chordal mean at the truth.
    axes = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    R_est = np.array([R @ ba.rot_exp(math.radians(0.3) * a) for a, R in zip(axes, R_true)])
    err = ba.camera_errors(R_est, c_true, R_true, c_true)
    assert err["rotation_error_deg"] == pytest.approx(0.3, rel=1e-9)
    assert err["position_error_rel"] < 1e-12
    # Move one centre; the Umeyama fit spreads it, so compare with a direct evaluation.
    c_est = c_true.copy()
    c_est[2] += [0.0, 0.0, 0.5]
    err = ba.camera_errors(R_true, c_est, R_true, c_true)
    s, Q, t = ba.umeyama(c_est, c_true)
    rms = np.sqrt(np.mean(np.sum((s * c_est @ Q.T + t - c_true) ** 2, axis=1)))
    path = np.linalg.norm(np.diff(c_true, axis=0), axis=1).sum()
    assert err["position_error_rel"] == pytest.approx(rms / path, rel=1e-12)
    assert 0.0 < err["position_error_rel"] < 0.5 / math.sqrt(n) / path


def test_rotation_angle_and_quaternions():
    rng = np.random.default_rng(11)
    for angle in (1e-9, 1e-3, 0.5, 3.0):
        axis = rng.normal(size=3)
        R = ba.rot_exp(angle * axis / np.linalg.norm(axis))
        assert ba.rotation_angle(R) == pytest.approx(angle, rel=1e-9)
        np.testing.assert_allclose(ba.matrix_from_quat(ba.quat_from_matrix(R)), R, atol=1e-14)


def test_the_written_model_is_the_scene(tmp_path):
    """pycolmap reads the truth model with the poses given and every observation within
    the noise of its projection; points at infinity are stored 1e7 m out."""
    scene = ba.make_scene("forward_far", 1000, cameras=8, points=80)
    ba.write_model(tmp_path, scene.R_true, scene.t_true, scene.points_true, scene.tracks)
    rec = pycolmap.Reconstruction(str(tmp_path))
    R, t = ba.read_poses(rec, len(scene.R_true))
    np.testing.assert_allclose(R, scene.R_true, atol=1e-12)
    np.testing.assert_allclose(t, scene.t_true, atol=1e-9)
    errors = []
    for image in rec.images.values():
        for p in image.points2D:
            uv = image.project_point(rec.points3D[p.point3D_id].xyz)
            errors.append(np.linalg.norm(np.asarray(uv).ravel() - p.xy))
    assert np.sqrt(np.mean(np.square(errors))) < 6 * scene.noise_px
    assert rec.num_points3D() == len(scene.tracks)
    assert 0 < scene.stats["points_at_infinity"] < scene.stats["points"]


def test_main_runs_every_arm_on_a_small_scene(tmp_path):
    result = ba.main(["--seeds", "1", "--first-seed", "1000", "--scenes", "forward_far",
                      "--cameras", "10", "--points", "250", "--max-iterations", "200",
                      "--arms", *ba.ARMS, "--json", str(tmp_path / "r.json"),
                      "--csv", str(tmp_path / "r.csv")])
    records = result["records"]
    assert [r["arm"] for r in records] == ba.ARMS
    for r in records:
        assert r["success"], r
        for key in ("rotation_error_deg", "rotation_error_umeyama_deg", "position_error_rel",
                    "solve_seconds"):
            assert math.isfinite(r[key]), (r["arm"], key)
        # The 0.5 degree start is adjusted to well below it.
        assert r["rotation_error_deg"] < r["start_rotation_error_deg"]
    summary = result["summary"]["forward_far"]
    assert set(summary["arms"]) == set(ba.ARMS)
    assert (tmp_path / "r.json").stat().st_size > 0 and (tmp_path / "r.csv").stat().st_size > 0
