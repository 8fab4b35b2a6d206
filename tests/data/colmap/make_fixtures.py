#!/usr/bin/env python3
"""Writes the COLMAP fixtures of tests/bundle_adjustment/colmap_model_test.cpp.

Each fixture is one synthetic model written by pycolmap twice, as text (<name>/txt) and as
binary (<name>/bin), so the test can check that both read to the same model:
  rig2            a rig of two PINHOLE cameras (the second with a sensor_from_rig pose),
                  2 frames, 2D points without a 3D point
  <model>         one camera of each model the reader accepts (simple_pinhole, pinhole,
                  simple_radial, radial, opencv), one rig, 2 frames

Made with pycolmap 4.2.1 (COLMAP 4 file formats, rigs.* and frames.* included):
  /tmp/pcv/bin/python tests/data/colmap/make_fixtures.py
Options are kept small (few points) so that every fixture stays a few KB.
"""
import os
import shutil

import pycolmap

HERE = os.path.dirname(os.path.abspath(__file__))

MODELS = {
    "simple_pinhole": (pycolmap.CameraModelId.SIMPLE_PINHOLE, [80.0, 32.0, 24.0]),
    "pinhole": (pycolmap.CameraModelId.PINHOLE, [80.0, 81.5, 32.0, 24.0]),
    "simple_radial": (pycolmap.CameraModelId.SIMPLE_RADIAL, [80.0, 32.0, 24.0, 0.05]),
    "radial": (pycolmap.CameraModelId.RADIAL, [80.0, 32.0, 24.0, 0.05, -0.01]),
    "opencv": (pycolmap.CameraModelId.OPENCV,
               [80.0, 81.5, 32.0, 24.0, 0.05, -0.01, 0.001, -0.002]),
}


def write(name, **options):
    pycolmap.set_random_seed(1)
    opts = pycolmap.SyntheticDatasetOptions(
        num_frames_per_rig=2, camera_width=64, camera_height=48, **options)
    reconstruction = pycolmap.synthesize_dataset(opts)
    for fmt, writer in (("txt", reconstruction.write_text), ("bin", reconstruction.write_binary)):
        out = os.path.join(HERE, name, fmt)
        shutil.rmtree(out, ignore_errors=True)
        os.makedirs(out)
        writer(out)


def main():
    assert pycolmap.__version__ == "4.2.1", pycolmap.__version__
    write("rig2", num_rigs=1, num_cameras_per_rig=2, num_points3D=4,
          num_points2D_without_point3D=2, camera_model_id=pycolmap.CameraModelId.PINHOLE,
          camera_params=MODELS["pinhole"][1])
    for name, (model, params) in MODELS.items():
        write(name, num_rigs=1, num_cameras_per_rig=1, num_points3D=3,
              num_points2D_without_point3D=1, camera_model_id=model, camera_params=params)


if __name__ == "__main__":
    main()
