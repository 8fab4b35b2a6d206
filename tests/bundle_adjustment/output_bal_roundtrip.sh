#!/bin/sh
# output_bal_roundtrip.sh APP DIR: solves the synthetic problem with --output-bal, then reads
# the file back with nothing changed (no structure-first pass, no iterations) and passes
# when the second run's initial cost is the first run's final cost (to the table's six
# digits) and its camera, point and observation counts are the first's.
app=$1
dir=$2
mkdir -p "$dir" || exit 1
first=$("$app" --quiet --points quaternion --synthetic-points 80 --max-iterations 20 \
        --output-bal "$dir/adjusted.txt") || { echo "first run failed" >&2; exit 1; }
printf '%s\n' "$first"
printf '%s\n' "$first" | grep -Eq "adjusted BAL problem written to +$dir/adjusted.txt" ||
  { echo "the written file is not reported" >&2; exit 1; }
second=$("$app" --quiet --points quaternion --bal "$dir/adjusted.txt" --structure-first off \
         --max-iterations 0) || { echo "second run failed" >&2; exit 1; }
printf '%s\n' "$second"
final=$(printf '%s\n' "$first" | sed -n 's/^ *final cost  *\([^ ]*\)$/\1/p')
initial=$(printf '%s\n' "$second" | sed -n 's/^ *initial cost  *\([^ ]*\)$/\1/p')
counts() { printf '%s\n' "$1" | sed -n 's/^ *\(cameras [0-9]* *points [0-9]* *observations [0-9]*\).*/\1/p'; }
if [ -z "$final" ] || [ "$final" != "$initial" ]; then
  echo "roundtrip: final cost '$final' of the first run, initial cost '$initial' read back" >&2
  exit 1
fi
if [ "$(counts "$first")" != "$(counts "$second")" ]; then
  echo "roundtrip: sizes differ: '$(counts "$first")' and '$(counts "$second")'" >&2
  exit 1
fi
echo "roundtrip: cost $final kept"
