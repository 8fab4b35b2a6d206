"""Shared fixtures: where the command-line apps are, for the tests that compare with them."""

import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def apps_dir():
    """The folder with the built apps (QUATFEAT_APPS_DIR, set by scripts/test.sh). A missing
    one fails the test rather than skipping it."""
    value = os.environ.get("QUATFEAT_APPS_DIR")
    if not value:
        pytest.fail("QUATFEAT_APPS_DIR is not set: point it at <build>/apps (scripts/test.sh does)")
    path = pathlib.Path(value)
    if not path.is_dir():
        pytest.fail(f"QUATFEAT_APPS_DIR={value} is not a folder")
    return path


@pytest.fixture(scope="session")
def data_dir():
    return ROOT / "data"
