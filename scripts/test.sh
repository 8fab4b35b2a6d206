#!/usr/bin/env bash
# Builds quatfeat with warnings as errors and runs every test (the README's test command):
# the C++ tests with ctest, then the Python package's with pytest (scripts/test-python.sh).
# Usage: scripts/test.sh [build-dir]      (default: build/test)
# Environment: QUATFEAT_CMAKE_ARGS adds CMake arguments (e.g. -DQUATFEAT_SANITIZE=ON);
#              QUATFEAT_CTEST_ARGS adds ctest arguments (e.g. -E Consumer);
#              QUATFEAT_PYTHON_TESTS=OFF leaves the Python tests out (and says so).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build/test}"
mkdir -p "$build"
build="$(cd "$build" && pwd)"  # absolute: the wheel's own CMake build reads it from elsewhere
"$root/scripts/install-deps.sh"

jobs="$(nproc 2>/dev/null || echo 2)"
# With the Python tests, the libraries are built position-independent so that the wheel
# links them (QUATFEAT_PREBUILT_LIBRARIES) instead of compiling src/ a second time.
pic=()
if [ "${QUATFEAT_PYTHON_TESTS:-ON}" != "OFF" ]; then
  pic=(-DCMAKE_POSITION_INDEPENDENT_CODE=ON)
fi
# shellcheck disable=SC2086
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DQUATFEAT_WERROR=ON \
      "${pic[@]}" ${QUATFEAT_CMAKE_ARGS:-}
cmake --build "$build" --parallel "$jobs"
# shellcheck disable=SC2086
ctest --test-dir "$build" --output-on-failure --parallel "$jobs" ${QUATFEAT_CTEST_ARGS:-}
# The Python package (pip install into a venv under the build folder, then pytest), with the
# apps just built for the tests that compare against them. QUATFEAT_PYTHON_TESTS=OFF skips it.
if [ "${QUATFEAT_PYTHON_TESTS:-ON}" = "OFF" ]; then
  echo "test.sh: QUATFEAT_PYTHON_TESTS=OFF: the Python tests were not run"
else
  QUATFEAT_APPS_DIR="$build/apps" QUATFEAT_PREBUILT_LIBRARIES="$build" \
    "$root/scripts/test-python.sh" "$build/python"
fi
