#!/usr/bin/env bash
# Builds quatfeat with warnings as errors and runs every test (the README's test command).
# Usage: scripts/test.sh [build-dir]      (default: build/test)
# Environment: QUATFEAT_CMAKE_ARGS adds CMake arguments (e.g. -DQUATFEAT_SANITIZE=ON);
#              QUATFEAT_CTEST_ARGS adds ctest arguments (e.g. -E Consumer).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build/test}"
"$root/scripts/install-deps.sh"

jobs="$(nproc 2>/dev/null || echo 2)"
# shellcheck disable=SC2086
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DQUATFEAT_WERROR=ON \
      ${QUATFEAT_CMAKE_ARGS:-}
cmake --build "$build" --parallel "$jobs"
# shellcheck disable=SC2086
ctest --test-dir "$build" --output-on-failure --parallel "$jobs" ${QUATFEAT_CTEST_ARGS:-}
