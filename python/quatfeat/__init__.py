"""quatfeat: the unit-quaternion parameterization of point features (Maley and Huang).

The classes and functions are those of the C++ library (include/quatfeat/), bound with
nanobind; quatfeat.batch works on arrays of features. bundle_adjust (with Ceres),
triangulation_experiment and init_bound run the apps; copy_colmap_model reads and writes
COLMAP models. See docs/python.md.
"""

import os as _os

from . import _quatfeat

# The apps' plot=True runs the plot scripts shipped with the package (quatfeat/plots), not
# those of a source tree that may not exist here ($QUATFEAT_PLOT_DIR still wins).
_plots = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "plots")
if _os.path.isdir(_plots):
    _quatfeat._set_plot_script_dir(_plots)
from ._apps import bundle_adjust, init_bound, triangulation_experiment
from ._quatfeat import (
    FeatureQuaternion,
    __version__,
    batch,
    copy_colmap_model,
    initial_covariance,
    project,
    transform,
)

__all__ = [
    "FeatureQuaternion",
    "__version__",
    "batch",
    "bundle_adjust",
    "copy_colmap_model",
    "init_bound",
    "initial_covariance",
    "project",
    "transform",
    "triangulation_experiment",
]
