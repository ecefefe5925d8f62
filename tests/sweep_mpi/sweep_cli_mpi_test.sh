#!/usr/bin/env bash
# `neurotile sweep` of examples/sweep-tiny.json under `mpirun --oversubscribe -n 3` writes the same
# results file, byte for byte, as the single-process sweep, and the same Pareto front (timings,
# the `*_s` fields, aside).
# Usage: sweep_cli_mpi_test.sh NEUROTILE MPIEXEC SOURCE_DIR DIR
set -euo pipefail
neurotile=$1
mpiexec=$2
source_dir=$3
dir=$4
rm -rf "$dir"
mkdir -p "$dir"
cp "$source_dir/examples/sweep-tiny.json" "$dir/spec.json"
"$neurotile" init-checkpoint --model tiny --seed 0 -o "$dir/tiny.safetensors" > /dev/null

"$neurotile" sweep "$dir/spec.json" --results "$dir/one.jsonl" --json "$dir/one.json" > /dev/null
timeout 120 "$mpiexec" --oversubscribe -n 3 "$neurotile" sweep "$dir/spec.json" \
  --results "$dir/three.jsonl" --json "$dir/three.json" > "$dir/three.txt"

cmp "$dir/one.jsonl" "$dir/three.jsonl" || { echo "FAIL: the 3-rank results differ" >&2; exit 1; }
front() {
  python3 -c 'import json, sys
front = json.load(open(sys.argv[1]))["front"]
print(json.dumps([{k: v for k, v in p.items() if not k.endswith("_s")} for p in front], sort_keys=True))' "$1"
}
[ "$(front "$dir/one.json")" = "$(front "$dir/three.json")" ] || { echo "FAIL: the fronts differ" >&2; exit 1; }
# The table is printed once, by rank 0.
[ "$(grep -c '^Pareto front' "$dir/three.txt")" = 1 ] || { echo "FAIL: the table was not printed once" >&2; exit 1; }
echo "PASS: $(($(wc -l < "$dir/one.jsonl") - 1)) points, identical over 3 ranks"
