#!/usr/bin/env bash
# The simulator against the fixed-point interpreter on the paper-sized synthetic libero model:
# the checkpoint compiled for tianjic (anneal) and loihi (greedy), each binary simulated with
# --check, which fails unless every output element is equal bit for bit.
# Usage: libero_bit_exact.sh NEUROTILE CHECKPOINT DIR (CHECKPOINT: init-checkpoint --model libero)
set -euo pipefail
exe=$1
checkpoint=$2
dir=$3
mkdir -p "$dir"
for target in "tianjic anneal" "loihi greedy"; do
  set -- $target
  "$exe" compile "$checkpoint" --hw "$1" --strategy "$2" --report-count 0 \
    -o "$dir/libero-$1.ntb" > /dev/null
  "$exe" simulate "$dir/libero-$1.ntb" --synthetic --seed 3 --check --json "$dir/sim-$1.json" \
    | grep "check against"
done
rm -rf "$dir"
