"""The command-line apps as functions: keyword arguments are the apps' flags, the result is
the JSON document the app writes with --json, as a dict.

A keyword is its flag with underscores for dashes (max_iterations -> --max-iterations). True
gives a bare flag, False and None leave the flag out, a list or tuple gives the flag once a
value. The apps run quietly (--quiet) and what they print is discarded. Bad flags or input
raise ValueError with the app's message, a failed run RuntimeError.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from typing import Any, Dict, List

from . import _quatfeat


def _text(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            return str(value)
        return repr(value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)


def _arguments(options: Dict[str, Any]) -> List[str]:
    """The flags for keyword arguments: --name=value, --name for True, nothing for
    False/None, and --name=v once for each v of a list or tuple."""
    args: List[str] = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if hasattr(value, "tolist"):  # a numpy array or scalar (numpy is not imported here:
            value = value.tolist()  # stubgen imports this package at build time without it)
        if value is True:
            args.append(flag)
        elif value is False or value is None:
            continue
        elif isinstance(value, (list, tuple)):
            args.extend(f"{flag}={_text(v)}" for v in value)
        else:
            args.append(f"{flag}={_text(value)}")
    return args


def _run(app: str, options: Dict[str, Any]) -> Dict[str, Any]:
    options = dict(options)
    options.pop("quiet", None)  # always quiet
    for reserved in ("help", "version"):
        if reserved in options:
            raise ValueError(f"{reserved!r} is not an option of this function (see its docstring)")
    stage, code, report, _out, err = _quatfeat._run_app(app, _arguments(options) + ["--quiet"])
    if code == 2:
        raise ValueError(err.strip() or f"{app}: bad input (exit code 2)")
    if code != 0:
        raise RuntimeError(err.strip() or f"{app}: failed (exit code {code})")
    if stage != "run" or not report:
        raise RuntimeError(f"{app}: no report ({stage}, exit code {code})")
    return json.loads(report)


def bundle_adjust(bal_path: "str | os.PathLike[str] | None" = None, points: str = "quaternion",
                  **options: Any) -> Dict[str, Any]:
    """Bundle adjustment (quatfeat-bundle-adjust) of the BAL problem at bal_path, or of a
    COLMAP model with colmap=DIR (text or binary; output=DIR writes the adjusted model there
    in the same format, overwrite=True lets it replace an existing folder, the input
    included, refine_intrinsics=True refines focal lengths and radial distortion), or of the
    synthetic problem when neither is given: the dict of the app's --json document (costs,
    RMS errors, iterations, timings, cheirality counts; for COLMAP also the ids of the points
    written at infinity). Options are the app's flags, e.g. max_iterations=20,
    solver="dense_schur", perturb_depth=0.5, fix_cameras=True; files (json=, csv=,
    points_csv=, output_bal=, plot=) are written only when asked for. Needs a quatfeat built
    with Ceres."""
    if "bundle_adjust" not in _quatfeat._apps:
        raise RuntimeError("this quatfeat was built without Ceres: bundle_adjust is not available")
    return _run("bundle_adjust", {"bal": bal_path, "points": points, **options})


def _with_outputs(app: str, options: Dict[str, Any], outputs: Dict[str, str]) -> Dict[str, Any]:
    """Runs app with each output option of outputs (option -> file name) that the caller did
    not give pointed into a temporary folder, removed on return."""
    with tempfile.TemporaryDirectory(prefix="quatfeat-") as tmp:
        full = dict(options)
        for key, name in outputs.items():
            if full.get(key) is None:
                full[key] = os.path.join(tmp, name)
        return _run(app, full)


def triangulation_experiment(**options: Any) -> Dict[str, Any]:
    """The paper's Test 1, two-view triangulation (quatfeat-triangulation): the dict of the
    JSON document it writes, with the sweep's under "sweep" when sweep=True. Options are the
    app's flags, e.g. trials=200, depths=[1.0, 10.0], parameterizations=["quaternion"],
    seed=3. The JSON and CSV files are written only where json=, csv= or sweep_json= say;
    plot=True needs csv= (the plots go into that folder)."""
    if options.get("plot") and options.get("csv") is None:
        raise ValueError("plot=True draws into the csv= folder: give csv=")
    return _with_outputs("triangulation", options,
                         {"json": "triangulation.json", "csv": "csv",
                          "sweep_json": "triangulation_sweep.json"})


def init_bound(**options: Any) -> Dict[str, Any]:
    """The paper's Test 2, the error of a feature initialized at infinity
    (quatfeat-init-bound): the dict of the JSON document it writes. Options are the app's
    flags, e.g. samples=100000, seed=2. The JSON and CSV files are written only where json=
    or csv= say; plot=True needs csv= (the plot is drawn from it) and writes plot_file=."""
    if options.get("plot") and options.get("csv") is None:
        raise ValueError("plot=True draws from the csv= file: give csv=")
    return _with_outputs("init_bound", options,
                         {"json": "init_bound.json", "csv": "init_bound_samples.csv"})
