"""bundle_adjust, triangulation_experiment and init_bound against the command-line apps:
the same JSON keys and values (timings apart), and the exit codes as exceptions."""

import json
import math
import subprocess

import pytest

import quatfeat

# Wall-clock figures, which differ from run to run.
TIMING_KEYS = {"solve_seconds", "structure_first_seconds", "repair_seconds",
               "seconds_per_iteration", "cpu_seconds_per_iteration", "seconds", "cpu_seconds",
               "seconds_per_jacobian_evaluation", "seconds_per_linear_solve"}


def _run_cli(binary, args, json_path):
    assert binary.is_file(), f"{binary} is not built"
    subprocess.run([str(binary), *args, "--json", str(json_path), "--quiet"], check=True,
                   stdout=subprocess.DEVNULL)
    return json.loads(json_path.read_text())


def _strip_timings(value):
    if isinstance(value, dict):
        return {k: _strip_timings(v) for k, v in value.items() if k not in TIMING_KEYS}
    if isinstance(value, list):
        return [_strip_timings(v) for v in value]
    return value


def _assert_same_report(cli, py):
    assert set(py) == set(cli)
    assert _strip_timings(py) == _strip_timings(cli)


def _bal(data_dir):
    return str(data_dir / "bal" / "dubrovnik-3-7-pre.txt.bz2")


def test_bundle_adjust_matches_cli(apps_dir, data_dir, tmp_path):
    bal = _bal(data_dir)
    cli = _run_cli(apps_dir / "bundle_adjust" / "quatfeat-bundle-adjust", ["--bal", bal],
                   tmp_path / "cli.json")
    py = quatfeat.bundle_adjust(bal)
    _assert_same_report(cli, py)
    assert py["points"] == "quaternion" and py["bal"] == bal
    assert py["final_cost"] < py["initial_cost"]
    assert py["solve_seconds"] > 0.0


def test_bundle_adjust_options_match_cli_flags(apps_dir, data_dir, tmp_path):
    bal = _bal(data_dir)
    cli = _run_cli(apps_dir / "bundle_adjust" / "quatfeat-bundle-adjust",
                   ["--bal", bal, "--points", "cartesian", "--max-iterations", "3",
                    "--perturb-depth", "0.25", "--seed", "4", "--fix-cameras"],
                   tmp_path / "cli.json")
    py = quatfeat.bundle_adjust(bal, points="cartesian", max_iterations=3, perturb_depth=0.25,
                                seed=4, fix_cameras=True, verbose=False, csv=None)
    _assert_same_report(cli, py)
    assert py["max_iterations"] == 3 and py["fix_cameras"] is True
    assert py["perturb_depth"] == 0.25


def test_bundle_adjust_writes_json_when_asked(data_dir, tmp_path):
    out = tmp_path / "ba.json"
    py = quatfeat.bundle_adjust(_bal(data_dir), max_iterations=2, json=out)
    assert _strip_timings(json.loads(out.read_text())) == _strip_timings(py)


def test_bundle_adjust_output_bal_reads_back_at_the_final_cost(data_dir, tmp_path):
    out = tmp_path / "adjusted.txt.bz2"
    first = quatfeat.bundle_adjust(_bal(data_dir), max_iterations=10, output_bal=out)
    assert first["output_bal"] == str(out) and out.is_file()
    again = quatfeat.bundle_adjust(str(out), structure_first="off", max_iterations=0)
    assert again["num_observations"] == first["num_observations"]
    assert math.isclose(again["initial_cost"], first["final_cost"], rel_tol=1e-9)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"points": "bogus"}, "points"),
        ({"max_iterations": "many"}, "max-iterations"),
        ({"no_such_flag": 1}, "no-such-flag"),
        ({"help": True}, "help"),
    ],
)
def test_bundle_adjust_bad_flags_raise_value_error(data_dir, kwargs, message):
    with pytest.raises(ValueError, match=message):
        quatfeat.bundle_adjust(_bal(data_dir), **kwargs)


def test_bundle_adjust_missing_file_is_value_error(tmp_path):
    with pytest.raises(ValueError, match="quatfeat-bundle-adjust"):
        quatfeat.bundle_adjust(str(tmp_path / "missing.txt"))


def test_bundle_adjust_output_in_missing_folder_is_value_error_before_the_solve(data_dir, tmp_path):
    with pytest.raises(ValueError, match="--json: the folder .* does not exist"):
        quatfeat.bundle_adjust(_bal(data_dir), max_iterations=1,
                               json=str(tmp_path / "no" / "such" / "dir.json"))


def test_bundle_adjust_output_that_is_a_folder_is_value_error_before_the_solve(data_dir, tmp_path):
    with pytest.raises(ValueError, match="--json: .* is a folder"):
        quatfeat.bundle_adjust(_bal(data_dir), max_iterations=1, json=str(tmp_path))


def test_bundle_adjust_unwritable_output_is_runtime_error(data_dir):
    # The folder exists, but no file can be made in it: found when the file is written.
    with pytest.raises(RuntimeError, match="cannot write"):
        quatfeat.bundle_adjust(_bal(data_dir), max_iterations=1, json="/proc/quatfeat-test.json")


def test_triangulation_matches_cli(apps_dir, tmp_path):
    args = ["--trials", "20", "--depths", "1", "10", "--seed", "5", "--csv", str(tmp_path / "csv")]
    cli = _run_cli(apps_dir / "triangulation" / "quatfeat-triangulation", args,
                   tmp_path / "cli.json")
    py = quatfeat.triangulation_experiment(trials=20, depths=[1.0, 10.0], seed=5)
    _assert_same_report(cli, py)


def test_triangulation_writes_no_file_unless_asked(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    quatfeat.triangulation_experiment(trials=5, depths=[2.0], parameterizations=["quaternion"])
    assert list(tmp_path.iterdir()) == []
    quatfeat.triangulation_experiment(trials=5, depths=[2.0], json="t.json")
    assert (tmp_path / "t.json").is_file()


def test_triangulation_bad_flag_is_value_error():
    with pytest.raises(ValueError, match="trials"):
        quatfeat.triangulation_experiment(trials=0)
    with pytest.raises(ValueError, match="parameterizations"):
        quatfeat.triangulation_experiment(parameterizations=["nope"])


def test_init_bound_matches_cli(apps_dir, tmp_path):
    cli = _run_cli(apps_dir / "init_bound" / "quatfeat-init-bound",
                   ["--samples", "3000", "--seed", "9", "--csv", str(tmp_path / "s.csv")],
                   tmp_path / "cli.json")
    py = quatfeat.init_bound(samples=3000, seed=9)
    _assert_same_report(cli, py)


def test_init_bound_bad_flag_is_value_error():
    with pytest.raises(ValueError, match="samples"):
        quatfeat.init_bound(samples=-3)


def test_float_flags_round_trip():
    assert quatfeat._apps._arguments({"noise": 0.1, "on": True, "off": False, "none": None,
                                      "depths": (1.5, 2), "name": "x"}) == [
        "--noise=0.1", "--on", "--depths=1.5", "--depths=2", "--name=x"]
    assert float(quatfeat._apps._arguments({"a": math.pi})[0].split("=")[1]) == math.pi


def test_numpy_values_become_flags():
    import numpy as np

    assert quatfeat._apps._arguments({"depths": np.array([1.0, 2.5]), "seed": np.int64(3),
                                      "on": np.bool_(True)}) == [
        "--depths=1.0", "--depths=2.5", "--seed=3", "--on"]


def test_run_app_has_every_app_executable(apps_dir):
    """_apps is the registry (src/apps/registry.hpp): every app executable of the build,
    each under apps/<name>/ (quatfeat-benchmarks is Google Benchmark's, not an app)."""
    built = {p.name for p in apps_dir.glob("*/quatfeat-*") if p.is_file()}
    built.discard("quatfeat-benchmarks")
    expected = {"quatfeat-" + name.replace("_", "-") for name in quatfeat._quatfeat._apps}
    assert built == expected
    for name in quatfeat._quatfeat._apps:
        executable = "quatfeat-" + name.replace("_", "-")
        assert (apps_dir / name / executable).is_file()
        stage, code, report, out, _err = quatfeat._quatfeat._run_app(name, ["--help"])
        assert (stage, code, report) == ("parse", 0, "")
        assert f"Usage: {executable}" in out


def test_run_app_bad_flag_and_unknown_app():
    stage, code, report, _out, err = quatfeat._quatfeat._run_app("numeric_edges",
                                                                ["--no-such-flag"])
    assert (stage, code, report) == ("parse", 2, "")
    assert "--no-such-flag" in err
    with pytest.raises(ValueError, match="unknown app nope"):
        quatfeat._quatfeat._run_app("nope", [])
