"""quatfeat.bundle_adjust on COLMAP models, with pycolmap (PyPI) as the independent writer,
reader and peer adjuster: pycolmap synthesizes a noisy model, quatfeat adjusts it and writes it
back, and pycolmap reads the result, measures its reprojection errors and runs its own bundle
adjustment from the same start."""

from __future__ import annotations

import math
import os

import numpy as np
import pycolmap
import pytest

import quatfeat


def _synthesize(folder, fmt: str, seed: int, camera_model: str = "SIMPLE_RADIAL",
                params=None):
    """A pycolmap scene (2 rigs of one camera, 6 frames each, 120 points), perturbed poses
    and 0.7 px pixel noise, written to folder in fmt ("text" or "binary")."""
    pycolmap.set_random_seed(seed)
    options = pycolmap.SyntheticDatasetOptions()
    options.num_rigs = 2
    options.num_cameras_per_rig = 1
    options.num_frames_per_rig = 6
    options.num_points3D = 120
    options.num_points2D_without_point3D = 7
    options.camera_model_id = getattr(pycolmap.CameraModelId, camera_model)
    if params is not None:
        options.camera_params = params
    reconstruction = pycolmap.synthesize_dataset(options)
    noise = pycolmap.SyntheticNoiseOptions()
    noise.point2D_stddev = 0.7
    noise.rig_from_world_rotation_stddev = 0.3
    noise.rig_from_world_translation_stddev = 0.02
    noise.point3D_stddev = 0.02
    pycolmap.synthesize_noise(noise, reconstruction)
    os.makedirs(folder, exist_ok=True)
    if fmt == "text":
        reconstruction.write_text(str(folder))
    else:
        reconstruction.write_binary(str(folder))
    return reconstruction


def _residuals(reconstruction) -> np.ndarray:
    """Every observation's reprojection error (pixels) by pycolmap's own projection."""
    errors = []
    for image in reconstruction.images.values():
        for p2 in image.points2D:
            if not p2.has_point3D():
                continue
            uv = image.project_point(reconstruction.points3D[p2.point3D_id].xyz)
            assert uv is not None
            errors.append(np.linalg.norm(np.asarray(uv).ravel() - p2.xy))
    return np.asarray(errors)


def _rms(reconstruction) -> float:
    e = _residuals(reconstruction)
    return math.sqrt(float(np.mean(e * e)))


def _tracks(reconstruction):
    return {pid: sorted((el.image_id, el.point2D_idx) for el in p.track.elements)
            for pid, p in reconstruction.points3D.items()}


def _points2d(reconstruction):
    return {iid: [(tuple(p.xy), p.point3D_id if p.has_point3D() else None)
                  for p in im.points2D]
            for iid, im in reconstruction.images.items()}


_MODELS = {
    "SIMPLE_PINHOLE": [1280.0, 512.0, 384.0],
    "PINHOLE": [1280.0, 1250.0, 512.0, 384.0],
    "SIMPLE_RADIAL": [1280.0, 512.0, 384.0, 0.05],
    "RADIAL": [1280.0, 512.0, 384.0, 0.05, -0.01],
    "OPENCV": [1280.0, 1250.0, 512.0, 384.0, 0.05, -0.01, 0.001, -0.002],
}


def _same_models(a, b):
    """Every number, id, name, track and 2D point equal (bit for bit)."""
    assert {i: (c.model.name, c.width, c.height, list(c.params)) for i, c in a.cameras.items()} == \
        {i: (c.model.name, c.width, c.height, list(c.params)) for i, c in b.cameras.items()}
    for iid, image in a.images.items():
        other = b.images[iid]
        assert (image.name, image.camera_id, image.frame_id) == \
            (other.name, other.camera_id, other.frame_id)
        assert list(image.cam_from_world().rotation.quat) == \
            list(other.cam_from_world().rotation.quat)
        assert list(image.cam_from_world().translation) == list(other.cam_from_world().translation)
    assert set(a.images.keys()) == set(b.images.keys())
    assert {i: (list(p.xyz), list(p.color), p.error) for i, p in a.points3D.items()} == \
        {i: (list(p.xyz), list(p.color), p.error) for i, p in b.points3D.items()}
    assert _tracks(a) == _tracks(b)
    assert _points2d(a) == _points2d(b)
    assert sorted(a.rigs.keys()) == sorted(b.rigs.keys())
    assert {i: list(f.rig_from_world.translation) for i, f in a.frames.items()} == \
        {i: list(f.rig_from_world.translation) for i, f in b.frames.items()}


@pytest.mark.parametrize("model", sorted(_MODELS))
@pytest.mark.parametrize("fmt", ["text", "binary"])
def test_every_camera_model_round_trips_through_quatfeat(tmp_path, model, fmt):
    """pycolmap writes, quatfeat reads and writes (in both formats), pycolmap reads the
    same model: two cameras per model, 2D points without 3D points, rigs and frames."""
    written = _synthesize(tmp_path / "in", fmt, seed=11, camera_model=model, params=_MODELS[model])
    assert len(written.cameras) == 2
    for out_fmt in ("text", "binary"):
        out = tmp_path / out_fmt
        assert quatfeat.copy_colmap_model(tmp_path / "in", out, out_fmt) == out_fmt
        _same_models(pycolmap.Reconstruction(str(out)), pycolmap.Reconstruction(str(tmp_path / "in")))


def test_copy_of_a_malformed_model_names_the_file_and_line(tmp_path):
    _synthesize(tmp_path / "in", "text", seed=1)
    cameras = tmp_path / "in" / "cameras.txt"
    lines = cameras.read_text().splitlines()
    lines[-1] = lines[-1].replace("SIMPLE_RADIAL", "FISHEYE")
    cameras.write_text("\n".join(lines) + "\n")
    with pytest.raises(ValueError, match=r"cameras\.txt:\d+: .*FISHEYE"):
        quatfeat.copy_colmap_model(tmp_path / "in", tmp_path / "out")
    with pytest.raises(ValueError, match="not an empty folder"):
        quatfeat.copy_colmap_model(tmp_path / "in", tmp_path / "in")


@pytest.mark.parametrize("fmt", ["text", "binary"])
@pytest.mark.parametrize("points", ["quaternion", "inverse_depth", "cartesian"])
def test_adjusted_model_reads_back_in_pycolmap(tmp_path, fmt, points):
    start = _synthesize(tmp_path / "in", fmt, seed=3)
    report = quatfeat.bundle_adjust(colmap=tmp_path / "in", output=tmp_path / "out",
                                    points=points)
    assert report["colmap_format"] == fmt
    suffix = ".txt" if fmt == "text" else ".bin"
    for name in ("cameras", "images", "points3D", "rigs", "frames"):
        assert (tmp_path / "out" / (name + suffix)).is_file()
    adjusted = pycolmap.Reconstruction(str(tmp_path / "out"))
    # Nothing lost or reordered: the same tracks and 2D points (with and without 3D point).
    assert _tracks(adjusted) == _tracks(start)
    assert _points2d(adjusted) == _points2d(start)
    assert {c.model.name for c in adjusted.cameras.values()} == {"SIMPLE_RADIAL"}
    # pycolmap's reprojection errors of the written model are quatfeat's.
    assert _rms(start) == pytest.approx(report["initial_rms_reprojection_error"], abs=1e-6)
    assert _rms(adjusted) == pytest.approx(report["rms_reprojection_error"], abs=1e-6)
    assert report["rms_reprojection_error"] < 1.0 < 2.0 < report["initial_rms_reprojection_error"]
    assert report["points_written_at_infinity"] == []
    # Held intrinsics are written back unchanged.
    for cid, camera in start.cameras.items():
        assert list(adjusted.cameras[cid].params) == list(camera.params)


@pytest.mark.parametrize("model, params", [
    ("SIMPLE_RADIAL", None),
    ("PINHOLE", _MODELS["PINHOLE"]),
    ("OPENCV", [1280.0, 1250.0, 512.0, 384.0, 0.05, -0.01, 0.0, 0.0]),
    ("OPENCV", [1280.0, 1250.0, 512.0, 384.0, 0.05, -0.01, 0.002, -0.001]),
])
def test_same_objective_as_pycolmaps_bundle_adjuster(tmp_path, model, params):
    """From the same start, with the intrinsics held, pycolmap's bundle_adjustment and
    quatfeat's Cartesian points reach the same reprojection error: one objective, also for
    PINHOLE and OPENCV cameras with fx != fy (OPENCV with and without tangential terms)."""
    start = _synthesize(tmp_path / "in", "binary", seed=5, camera_model=model, params=params)
    report = quatfeat.bundle_adjust(colmap=tmp_path / "in", output=tmp_path / "out",
                                    points="cartesian", max_iterations=100)
    assert _rms(start) == pytest.approx(report["initial_rms_reprojection_error"], abs=1e-6)
    assert report["termination"] == "CONVERGENCE"
    peer = pycolmap.Reconstruction(str(tmp_path / "in"))
    options = pycolmap.BundleAdjustmentOptions()
    options.refine_focal_length = False
    options.refine_extra_params = False
    options.refine_principal_point = False
    pycolmap.bundle_adjustment(peer, options)
    ours = pycolmap.Reconstruction(str(tmp_path / "out"))
    assert _rms(peer) < 1.0 < 2.0 < _rms(start)
    # Same minimum: the sums of squares agree to 1e-4 (both stop at their tolerances).
    assert _rms(ours) == pytest.approx(_rms(peer), rel=1e-4)


def test_refined_intrinsics_stay_one_per_camera(tmp_path):
    _synthesize(tmp_path / "in", "text", seed=8, params=[1300.0, 512.0, 384.0, 0.04])
    report = quatfeat.bundle_adjust(colmap=tmp_path / "in", output=tmp_path / "out",
                                    refine_intrinsics=True)
    assert report["refine_intrinsics"] is True
    adjusted = pycolmap.Reconstruction(str(tmp_path / "out"))
    start = pycolmap.Reconstruction(str(tmp_path / "in"))
    for cid, camera in adjusted.cameras.items():
        f, cx, cy, k = camera.params
        f0, cx0, cy0, _ = start.cameras[cid].params
        assert (cx, cy) == (cx0, cy0)  # the principal point is held
        assert f != f0
    assert _rms(adjusted) == pytest.approx(report["rms_reprojection_error"], abs=1e-6)
    # pycolmap's own adjuster refines the same focal length and radial term by default.
    pycolmap.bundle_adjustment(start, pycolmap.BundleAdjustmentOptions())
    assert _rms(adjusted) == pytest.approx(_rms(start), rel=1e-4)


def test_refined_pinhole_focal_lengths_keep_their_ratio(tmp_path):
    """PINHOLE with fx != fy: --refine-intrinsics moves fx and fy together, fy / fx held."""
    _synthesize(tmp_path / "in", "text", seed=9, camera_model="PINHOLE",
                params=[1300.0, 1260.0, 512.0, 384.0])
    report = quatfeat.bundle_adjust(colmap=tmp_path / "in", output=tmp_path / "out",
                                    refine_intrinsics=True)
    adjusted = pycolmap.Reconstruction(str(tmp_path / "out"))
    start = pycolmap.Reconstruction(str(tmp_path / "in"))
    for cid, camera in adjusted.cameras.items():
        fx, fy, cx, cy = camera.params
        fx0, fy0, cx0, cy0 = start.cameras[cid].params
        assert (cx, cy) == (cx0, cy0)
        assert fx != fx0
        assert fy / fx == pytest.approx(fy0 / fx0, rel=1e-14)
    assert _rms(adjusted) == pytest.approx(report["rms_reprojection_error"], abs=1e-6)
    assert report["rms_reprojection_error"] < 1.0 < 2.0 < report["initial_rms_reprojection_error"]


def test_output_equal_to_input_needs_overwrite(tmp_path):
    _synthesize(tmp_path / "m", "text", seed=4)
    before = (tmp_path / "m" / "points3D.txt").read_text()
    with pytest.raises(ValueError, match="--overwrite"):
        quatfeat.bundle_adjust(colmap=tmp_path / "m", output=tmp_path / "m")
    assert (tmp_path / "m" / "points3D.txt").read_text() == before
    (tmp_path / "m" / "project.ini").write_text("kept\n")
    report = quatfeat.bundle_adjust(colmap=tmp_path / "m", output=tmp_path / "m", overwrite=True)
    assert (tmp_path / "m" / "points3D.txt").read_text() != before
    assert (tmp_path / "m" / "project.ini").read_text() == "kept\n"  # what else it held
    assert sorted(os.listdir(tmp_path)) == ["m"]  # no temporary folder left
    assert _rms(pycolmap.Reconstruction(str(tmp_path / "m"))) == pytest.approx(
        report["rms_reprojection_error"], abs=1e-6)


def test_rig_of_several_cameras_is_refused_by_name(tmp_path):
    pycolmap.set_random_seed(2)
    options = pycolmap.SyntheticDatasetOptions()
    options.num_rigs = 1
    options.num_cameras_per_rig = 2
    options.num_frames_per_rig = 4
    options.num_points3D = 50
    os.makedirs(tmp_path / "in")
    pycolmap.synthesize_dataset(options).write_binary(str(tmp_path / "in"))
    with pytest.raises(ValueError, match=r"rig \d+ has 2 sensors"):
        quatfeat.bundle_adjust(colmap=tmp_path / "in", output=tmp_path / "out")
    assert not (tmp_path / "out").exists()
