#!/usr/bin/env bash
# Builds the libFuzzer targets (fuzz/, Clang with ASan + UBSan) and runs each for
# SECONDS_PER_TARGET seconds (default 60) on a scratch copy of its seed corpus, one target
# per core at a time. Prints libFuzzer's "Done N runs in S second(s)" line per target and exits
# non-zero on any finding (crash, sanitizer report, leak, timeout, out-of-memory); the
# input that caused it is kept and its path printed.
# Usage: scripts/fuzz.sh [SECONDS_PER_TARGET]
# Environment: QUATFEAT_FUZZ_BUILD (default build/fuzz; a folder configured with
# QUATFEAT_BUILD_FUZZERS=ON is reused without reconfiguring), QUATFEAT_FUZZ_WORK (scratch
# folder, default a new temporary one), QUATFEAT_FUZZ_ARGS (more libFuzzer flags).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
seconds="${1:-60}"
case "$seconds" in
  '' | *[!0-9]* | 0) echo "fuzz.sh: SECONDS_PER_TARGET must be a positive integer, not '$seconds'" >&2; exit 2 ;;
esac
build="${QUATFEAT_FUZZ_BUILD:-$root/build/fuzz}"
"$root/scripts/install-deps.sh" clang libclang-rt-14-dev

# A build folder already configured with QUATFEAT_BUILD_FUZZERS=ON (e.g. CI's sanitizer build
# of the unit tests, whose libraries the fuzzers share) is reused as it is; otherwise the
# folder is configured for the fuzz targets only.
if ! grep -qs '^QUATFEAT_BUILD_FUZZERS:BOOL=ON$' "$build/CMakeCache.txt"; then
  cmake -S "$root" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
        -DCMAKE_CXX_COMPILER=clang++ -DQUATFEAT_BUILD_FUZZERS=ON -DQUATFEAT_WERROR=ON \
        -DQUATFEAT_BUILD_TESTS=OFF -DQUATFEAT_BUILD_APPS=OFF -DQUATFEAT_BUILD_BENCHMARKS=OFF \
        -DQUATFEAT_INSTALL=OFF >/dev/null
fi
cmake --build "$build" --target quatfeat-fuzzers --parallel "$(nproc 2>/dev/null || echo 2)"

work="${QUATFEAT_FUZZ_WORK:-$(mktemp -d "${TMPDIR:-/tmp}/quatfeat-fuzz.XXXXXX")}"
mkdir -p "$work"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
# fuzz_one EXE: runs one target on its corpus and writes its exit status to <log>.status.
fuzz_one() {
  local exe="$1" target what corpus artifacts log status=0
  target="$(basename "$exe")"
  what="${target#quatfeat-fuzz-}"
  corpus="$work/corpus/$target"
  artifacts="$work/findings/$target"
  log="$work/$target.log"
  mkdir -p "$corpus" "$artifacts"
  cp -r "$root/fuzz/corpus/$target/." "$corpus/" 2>/dev/null || true
  local dict=()
  [ -f "$root/fuzz/$what.dict" ] && dict=(-dict="$root/fuzz/$what.dict")
  # shellcheck disable=SC2086
  "$exe" "$corpus" "${dict[@]}" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 \
         -artifact_prefix="$artifacts/" -print_final_stats=1 ${QUATFEAT_FUZZ_ARGS:-} \
         >"$log" 2>&1 || status=$?
  echo "$status" >"$log.status"
}
# One target per core at a time: each still fuzzes for SECONDS_PER_TARGET on a core of its own.
jobs="$(nproc 2>/dev/null || echo 2)"
targets=()
for exe in "$build"/fuzz/quatfeat-fuzz-*; do
  [ -x "$exe" ] || continue
  targets+=("$exe")
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
  fuzz_one "$exe" &
done
wait
failed=()
for exe in "${targets[@]}"; do
  target="$(basename "$exe")"
  artifacts="$work/findings/$target"
  log="$work/$target.log"
  status="$(cat "$log.status" 2>/dev/null || echo "none")"
  done_line="$(grep -E '^Done [0-9]+ runs in [0-9]+ second' "$log" | tail -n 1 || true)"
  if [ "$status" = 0 ] && [ -n "$done_line" ]; then
    echo "$target: $done_line"
  else
    echo "$target: FINDING (exit $status); log $log" >&2
    grep -E 'ERROR: |SUMMARY: |property violated|runtime error' "$log" | head -n 5 >&2 || true
    ls "$artifacts"/* 2>/dev/null | sed 's/^/  input: /' >&2 || true
    failed+=("$target")
  fi
done
if [ ${#failed[@]} -gt 0 ]; then
  echo "fuzz.sh: findings in ${failed[*]} (logs and inputs in $work)" >&2
  exit 1
fi
echo "fuzz.sh: no findings (${seconds} s per target; scratch $work)"
