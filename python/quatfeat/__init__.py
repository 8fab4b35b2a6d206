"""quatfeat: the unit-quaternion parameterization of point features (Maley and Huang).

The classes and functions are those of the C++ library (include/quatfeat/), bound with
nanobind; quatfeat.batch works on arrays of features. bundle_adjust (with Ceres),
triangulation_experiment and init_bound run the apps. See docs/python.md.
"""

from . import _quatfeat
from ._apps import bundle_adjust, init_bound, triangulation_experiment
from ._quatfeat import (
    FeatureQuaternion,
    __version__,
    batch,
    initial_covariance,
    project,
    transform,
)

__all__ = [
    "FeatureQuaternion",
    "__version__",
    "batch",
    "bundle_adjust",
    "init_bound",
    "initial_covariance",
    "project",
    "transform",
    "triangulation_experiment",
]
