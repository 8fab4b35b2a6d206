#!/usr/bin/env bash
# Runs clang-tidy with the repository's .clang-tidy on every header (through the unit of
# tests/headers that includes them all, so Eigen and Ceres are parsed once, not once per
# header) and on every source file in src/; any warning is an error.
# Usage: scripts/check-tidy.sh [build-dir]   (default: build/tidy)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build/tidy}"
mkdir -p "$build"
build="$(cd "$build" && pwd)"
"$root/scripts/install-deps.sh"
# g++ 12 defaults to C++17, so CMake writes no -std flag; clang-tidy (clang 14) needs one.

# Only configured (the compile commands and the generated header units), never built.
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DCMAKE_EXPORT_COMPILE_COMMANDS=ON \
      -DQUATFEAT_BUILD_BENCHMARKS=OFF > "$build/configure.log" 2>&1 ||
  { cat "$build/configure.log"; exit 1; }

all_headers="$build/tests/headers/quatfeat_all_headers.cpp"
[ -f "$all_headers" ] || { echo "check-tidy: $all_headers was not generated" >&2; exit 1; }
mapfile -t units < <(echo "$all_headers"; cd "$root" && find src -name '*.cpp' | sort)
echo "check-tidy: ${#units[@]} translation units (all headers in one, src/)"
jobs="$(nproc 2>/dev/null || echo 2)"
if printf '%s\n' "${units[@]}" |
    (cd "$root" && xargs -P "$jobs" -n 1 clang-tidy -p "$build" --quiet --extra-arg=-std=c++17 2> "$build/tidy.log" >&2); then
  echo "check-tidy: clean"
else
  grep -E "(warning|error):" "$build/tidy.log" | sort -u | head -50
  echo "check-tidy: clang-tidy reported the above (.clang-tidy)" >&2
  exit 1
fi
