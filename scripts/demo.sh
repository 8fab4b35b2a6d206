#!/usr/bin/env bash
# The main demo: builds the apps (Release) and reproduces the paper's Test 1, triangulation
# of one point from two cameras at depths 10, 100 and 1000 with four parameterizations, and
# Test 2, the bound of the undelayed initialization; then bundle adjustment of the real BAL
# sample problem-49-7776-pre with cheiral feature quaternions, and the convergence benchmark
# of every point parameterization on the three samples in data/bal/ (about a minute).
# Results and figures go to out/demo/.
# Usage: scripts/demo.sh [extra flags for quatfeat-triangulation]
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="$root/build/demo"
out="$root/out/demo"
"$root/scripts/install-deps.sh"

jobs="$(nproc 2>/dev/null || echo 2)"
cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DQUATFEAT_BUILD_TESTS=OFF -DQUATFEAT_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --parallel "$jobs" --target quatfeat-triangulation quatfeat-init-bound \
      quatfeat-bundle-adjust quatfeat-ba-benchmark
mkdir -p "$out"

tri_plot=()
init_plot=()
ba_plot=()
bench_plot=()
# The apps look for matplotlib in python3 on PATH and in /usr/bin/python3 (Debian's package).
if python3 -c 'import matplotlib' >/dev/null 2>&1 || /usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1; then
  tri_plot=(--plot)
  init_plot=(--plot --plot-file "$out/fig5_init_bound.png")
  ba_plot=(--plot "$out/bundle_adjust_problem49.png")
  bench_plot=(--plot "$out/ba_benchmark.png")
else
  echo "(matplotlib not found: no figures; 'apt-get install python3-matplotlib' adds them)"
fi

"$build/apps/triangulation/quatfeat-triangulation" --json "$out/triangulation.json" \
    --csv "$out/triangulation" "${tri_plot[@]}" "$@"
"$build/apps/init_bound/quatfeat-init-bound" --json "$out/init_bound.json" \
    --csv "$out/init_bound.csv" "${init_plot[@]}"
"$build/apps/bundle_adjust/quatfeat-bundle-adjust" --bal "$root/data/bal/problem-49-7776-pre.txt.bz2" \
    --threads "$jobs" --max-iterations 100 --json "$out/bundle_adjust_problem49.json" \
    --csv "$out/bundle_adjust_problem49.csv" "${ba_plot[@]}"
"$build/apps/ba_benchmark/quatfeat-ba-benchmark" --bal "$root"/data/bal/*.bz2 --threads "$jobs" \
    --json "$out/ba_benchmark.json" --csv "$out/ba_benchmark.csv" "${bench_plot[@]}"
echo "Results in $out"
