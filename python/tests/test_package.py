"""The installed package: its type stubs and py.typed, and what it exports."""

import ast
import pathlib

import quatfeat


def _package_dir():
    return pathlib.Path(quatfeat.__file__).parent


def _stub_names(path):
    tree = ast.parse(path.read_text())
    return {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}


def test_py_typed_and_stubs_are_installed_and_parse():
    pkg = _package_dir()
    assert (pkg / "py.typed").is_file()
    top = _stub_names(pkg / "_quatfeat" / "__init__.pyi")
    for name in ("FeatureQuaternion", "initial_covariance", "transform", "project"):
        assert name in top
    assert {"boxplus", "boxminus", "transform", "project"} <= _stub_names(pkg / "_quatfeat" / "batch.pyi")


def test_batch_signatures_come_from_the_typed_arrays():
    """The batch functions' first overload is nanobind's own signature of the typed arrays
    (dtype and shape); the second takes any object."""
    doc = quatfeat.batch.transform.__doc__
    first, second = doc.splitlines()[:2]
    assert first.startswith("transform(F: ndarray[dtype=float64, shape=(*, 4), device='cpu'")
    assert "R_KJ: ndarray[dtype=float64, shape=(3, 3)" in first
    assert "-> tuple[numpy.ndarray[dtype=float64, shape=(*, 4)]" in first
    assert second.startswith("transform(F: object, R_KJ: object, p_J_K: object)")
    stub = (_package_dir() / "_quatfeat" / "batch.pyi").read_text()
    assert "def boxplus(F: Annotated[NDArray[numpy.float64], dict(shape=(None, 4)" in stub


def test_stub_methods_match_the_module():
    tree = ast.parse((_package_dir() / "_quatfeat" / "__init__.pyi").read_text())
    cls = next(n for n in tree.body if isinstance(n, ast.ClassDef) and n.name == "FeatureQuaternion")
    stubbed = {n.name for n in cls.body if isinstance(n, ast.FunctionDef)}
    public = {n for n in dir(quatfeat.FeatureQuaternion) if not n.startswith("_")}
    assert public <= stubbed


def test_all_names_exist():
    for name in quatfeat.__all__:
        assert hasattr(quatfeat, name), name


def test_plot_scripts_ship_with_the_package_and_the_apps_use_them(monkeypatch):
    pkg = _package_dir()
    repo_scripts = sorted(p.name for p in (pathlib.Path(__file__).parents[2] / "apps" / "plots").glob("*.py"))
    assert repo_scripts, "apps/plots/ holds the plot scripts"
    for name in repo_scripts:
        assert (pkg / "plots" / name).is_file(), name
    monkeypatch.delenv("QUATFEAT_PLOT_DIR", raising=False)
    assert pathlib.Path(quatfeat._quatfeat._plot_script_dir()) == pkg / "plots"
    monkeypatch.setenv("QUATFEAT_PLOT_DIR", "/elsewhere")
    assert quatfeat._quatfeat._plot_script_dir() == "/elsewhere"
