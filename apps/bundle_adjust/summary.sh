#!/bin/sh
# The bundle-adjustment summary of the README: full BA of problem-49-7776-pre.txt with every
# point model (from the file's start and from --perturb-depth 10), structure-only recovery from --perturb-depth 10 and 100, and the
# micro-benchmark ratios. Prints a Markdown report and writes it, with every run's JSON, to
# OUT_DIR.
#
#   apps/bundle_adjust/summary.sh [BUILD_DIR] [BAL_DIR] [OUT_DIR]
#
# BUILD_DIR (default: build) must hold quatfeat-bundle-adjust and quatfeat-benchmarks
# (a Release build). BAL_DIR (default: ../shared/data/bal beside the checkout) must hold
# problem-49-7776-pre.txt. OUT_DIR defaults to BUILD_DIR/ba-summary. Env: ITERATIONS
# (default 50), THREADS (default 1), SEED (default 1).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
repo=$(cd "$here/../.." && pwd)
build=${1:-$repo/build}
bal_dir=${2:-$repo/../shared/data/bal}
out=${3:-$build/ba-summary}
iterations=${ITERATIONS:-50}
threads=${THREADS:-1}
seed=${SEED:-1}
app=$build/apps/bundle_adjust/quatfeat-bundle-adjust
bench=$build/apps/benchmarks/quatfeat-benchmarks
bal=$bal_dir/problem-49-7776-pre.txt
for f in "$app" "$bench"; do
  [ -x "$f" ] || { echo "summary.sh: $f not found: build it first (cmake --build $build)" >&2; exit 2; }
done
[ -f "$bal" ] || { echo "summary.sh: $bal not found: pass the folder holding the BAL files" >&2; exit 2; }
mkdir -p "$out"

run() {  # run NAME ARGS...: one app run, its JSON to $out/NAME.json
  name=$1
  shift
  echo "summary.sh: $name" >&2
  "$app" --quiet --bal "$bal" --max-iterations "$iterations" --threads "$threads" --seed "$seed" \
    --json "$out/$name.json" "$@" > "$out/$name.txt"
}

run full_cartesian_autodiff --points cartesian --jacobians autodiff
run full_cartesian_analytic --points cartesian
run full_quaternion_analytic --points quaternion
run full_quaternion_autodiff --points quaternion --jacobians autodiff
run full_sphere_analytic --points sphere
for p in cartesian quaternion sphere; do
  run "full_k10_${p}" --points "$p" --perturb-depth 10 --compare-unperturbed
done
for k in 10 100; do
  for p in cartesian quaternion sphere; do
    run "structure_k${k}_${p}" --points "$p" --fix-cameras --perturb-depth "$k" --compare-unperturbed
    run "structure_joint_k${k}_${p}" --points "$p" --fix-cameras --perturb-depth "$k" \
      --compare-unperturbed --structure-solver joint
  done
done
echo "summary.sh: micro-benchmarks" >&2
"$bench" --benchmark_format=json --benchmark_out="$out/benchmarks.json" --benchmark_out_format=json \
  --benchmark_repetitions=5 --benchmark_report_aggregates_only=true --benchmark_min_time=0.2 > /dev/null
python3 "$here/summary.py" "$out" | tee "$out/summary.md"
