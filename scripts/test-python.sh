#!/usr/bin/env bash
# Builds the Python package with `pip install` into a venv in the build folder and runs its
# tests (python/tests) with pytest. scripts/test.sh calls it after the C++ tests.
# Usage: scripts/test-python.sh [build-dir]      (default: build/python)
# Environment: QUATFEAT_APPS_DIR, the folder with the built apps (<build>/apps), for the tests
#              that compare the bindings with the command-line apps; set by scripts/test.sh.
#              Without it those tests fail (they are never skipped).
#              QUATFEAT_PREBUILT_LIBRARIES, a configured and built quatfeat build folder
#              (Release, -DCMAKE_POSITION_INDEPENDENT_CODE=ON): the wheel links its src/
#              libraries instead of compiling them (set by scripts/test.sh).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build/python}"
"$root/scripts/install-deps.sh"

venv="$build/venv"
if [ ! -x "$venv/bin/python" ]; then
  /usr/bin/python3 -m venv "$venv"
fi
py="$venv/bin/python"
# The build requirements from pyproject.toml, installed once into the venv so that pip
# builds without an isolated environment (no second download), plus the test runner and
# pycolmap (the independent COLMAP reader, writer and bundle adjuster of test_colmap.py).
mapfile -t requires < <("$py" -c 'import tomllib, sys
print("\n".join(tomllib.load(open(sys.argv[1], "rb"))["build-system"]["requires"]))' \
  "$root/pyproject.toml")
"$py" -m pip install -q --disable-pip-version-check "${requires[@]}" numpy pytest pycolmap

prebuilt=()
if [ -n "${QUATFEAT_PREBUILT_LIBRARIES:-}" ]; then
  libraries="$(cd "$QUATFEAT_PREBUILT_LIBRARIES" && pwd)"
  prebuilt=(--config-settings=cmake.define.QUATFEAT_PREBUILT_LIBRARIES="$libraries")
  echo "test-python: the wheel links the libraries of $libraries"
fi
start=$(date +%s)
CMAKE_GENERATOR=Ninja CMAKE_BUILD_PARALLEL_LEVEL=2 \
  "$py" -m pip install -q --disable-pip-version-check --no-build-isolation \
  --config-settings=build-dir="$build/wheel" --config-settings=cmake.define.QUATFEAT_WERROR=ON \
  "${prebuilt[@]}" "$root"
echo "test-python: pip install took $(( $(date +%s) - start )) s"

cd "$root"
"$py" -m pytest -ra -p no:cacheprovider python/tests
