#!/usr/bin/env bash
# How a sweep's time scales with its number of points and with MPI ranks (docs/performance.md,
# "Design-space sweeps"). On the model MODEL (default small): Latin-hypercube samples of N points of a spec over
# clock_mhz, router_delay_cycles, placer and weight_bits (5 chips), each run in one process and,
# when the build has MPI, under `mpirun --oversubscribe -n R` (R - 1 worker ranks: rank 0 only
# coordinates). Prints one row per run: points, ranks, wall and CPU seconds (/usr/bin/time, the
# whole job), points per hour, the summed per-point times of the results' side file (compile:
# the shared stages, paid by the first point that needs each; simulate: every point's own
# timing and energy run) and the shared work the sweep reports.
#
#   MODEL=tiny bench/sweep_scaling.sh [BUILD] [WORK]      BUILD holds neurotile (default build)
set -euo pipefail
build="${1:-build}"
work="${2:-$(mktemp -d /tmp/sweep-scaling.XXXXXX)}"
mkdir -p "$work"
neurotile="$(cd "$build" && pwd)/neurotile"
model="${MODEL:-small}"
"$neurotile" init-checkpoint --model "$model" --seed 0 -o "$work/model.safetensors" > /dev/null
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
mpi=0
if ldd "$neurotile" | grep -q libmpi; then mpi=1; fi

echo "$model; $("$neurotile" --version | head -1); $(nproc) cores; load $(cut -d' ' -f1-3 /proc/loadavg); $(date -u '+%Y-%m-%d %H:%M UTC')"
printf '%-7s %-6s %8s %8s %10s %10s %10s  %s\n' points ranks "wall s" "CPU s" "points/h" "compile s" "simulate s" "shared work"
for n in 16 32 64; do
  cat > "$work/spec-$n.json" <<SPEC
{"checkpoint": "model.safetensors", "hw": "tianjic", "observation": {"synthetic": true, "seed": 0},
 "axes": {"chips": [5], "clock_mhz": {"from": 100, "to": 400, "step": 20},
          "router_delay_cycles": [1, 2, 3, 4], "placer": ["sequential", "hilbert", "greedy", "anneal"],
          "weight_bits": [4, 8]},
 "sample": {"kind": "latin_hypercube", "count": $n, "seed": 1}}
SPEC
  for ranks in 1 2 3; do
    [ "$ranks" -gt 1 ] && [ "$mpi" = 0 ] && continue
    rm -f "$work/r-$n-$ranks.jsonl" "$work/r-$n-$ranks.times.jsonl"
    launch=()
    [ "$ranks" -gt 1 ] && launch=(mpirun --oversubscribe -n "$ranks")
    /usr/bin/time -f '%e %U %S' -o "$work/time" "${launch[@]}" "$neurotile" sweep "$work/spec-$n.json" \
      --results "$work/r-$n-$ranks.jsonl" --json "$work/r-$n-$ranks.json" > "$work/log-$n-$ranks.txt"
    read -r wall user sys < "$work/time"
    python3 - "$work/r-$n-$ranks.json" "$n" "$ranks" "$wall" "$user" "$sys" "$work/r-$n-$ranks.times.jsonl" <<'PY'
import json, sys
j = json.load(open(sys.argv[1]))
times = [json.loads(line) for line in open(sys.argv[7]) if line.strip()]
compile_s = sum(t.get("compile_s", 0) for t in times)
simulate_s = sum(t.get("simulate_s", 0) for t in times)
n, ranks, wall, user, sys_ = int(sys.argv[2]), sys.argv[3], float(sys.argv[4]), float(sys.argv[5]), float(sys.argv[6])
w = j["shared_work"]
print(f"{n:<7} {ranks:<6} {wall:8.2f} {user + sys_:8.2f} {n * 3600 / wall:10.0f} {compile_s:10.2f} {simulate_s:10.2f}  "
      f"{w['quantizations']} quantizations, {w['partitions']} partitions, {w['mappings']} mappings")
PY
  done
done
