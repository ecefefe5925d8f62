#!/usr/bin/env bash
# Measures the steps whose speed goals docs/performance.md tracks and prints one table: wall
# seconds (the best of --repeat runs for a step whose first run is under 20 s), CPU seconds
# (user + sys of that run), peak resident memory (/usr/bin/time), each step's goal and whether it
# is met, with the machine, the load, the date and the build's commit (bench/README.md).
#
#   bench/run.sh [options] [BUILD] [WORK]
#     BUILD          the build folder holding neurotile (default: build)
#     WORK           where checkpoints, binaries and JSON go (default: a new folder under /tmp);
#                    a training-form checkpoint already there is used again
#     --quick        the tiny model instead of libero, no demo: checks the script in seconds
#     --model M      the model of every step (default libero)
#     --no-demo      skip `neurotile demo` (minutes on libero)
#     --ctest        also time the README's test command's tests (`ctest --test-dir BUILD -j2`)
#     --repeat N     runs of the cheap steps, best wall kept (default 3)
#     --lock FILE    run each step under `flock FILE` (one heavy step at a time machine-wide)
#     --json FILE    also write the table as JSON
#
# The goals are those of libero on a 2-core machine; a --quick table prints them too, so its
# "met" column says nothing about libero. Exits non-zero when a step fails, not when a goal is
# missed.
set -euo pipefail

usage() { sed -n '2,21p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

build=build work="" model=libero demo=1 ctest=0 repeat=3 lock="" json=""
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    --quick) model=tiny; demo=0 ;;
    --model) model=${2:?--model needs a name}; shift ;;
    --no-demo) demo=0 ;;
    --ctest) ctest=1 ;;
    --repeat) repeat=${2:?--repeat needs a count}; shift ;;
    --lock) lock=${2:?--lock needs a file}; shift ;;
    --json) json=${2:?--json needs a file}; shift ;;
    -h|--help) usage ;;
    -*) echo "run.sh: unknown option '$1'" >&2; usage ;;
    *) positional+=("$1") ;;
  esac
  shift
done
[ ${#positional[@]} -le 2 ] || { echo "run.sh: give at most BUILD and WORK" >&2; usage; }
[ ${#positional[@]} -ge 1 ] && build=${positional[0]}
[ ${#positional[@]} -ge 2 ] && work=${positional[1]}
[[ "$repeat" =~ ^[1-9][0-9]*$ ]] || { echo "run.sh: --repeat must be a positive count, not '$repeat'" >&2; exit 2; }

nt=$(cd "$build" 2>/dev/null && pwd || true)/neurotile
if [ ! -x "$nt" ]; then
  echo "run.sh: no neurotile in '$build': build it first (cmake --build $build --target neurotile)" >&2
  exit 2
fi
[ -x /usr/bin/time ] || { echo "run.sh: needs /usr/bin/time (Debian package 'time')" >&2; exit 2; }
[ -n "$work" ] || work=$(mktemp -d /tmp/neurotile-run.XXXXXX)
mkdir -p "$work"
work=$(cd "$work" && pwd)
rows="$work/rows.tsv"
: > "$rows"

locked=()
[ -n "$lock" ] && locked=(flock "$lock")

# measure NAME CMD...: runs CMD (under the lock), its output in WORK/NAME.log; sets last_wall,
# last_cpu (user + sys) and last_kb (peak resident kB). Fails the script when CMD fails.
measure() {
  local name=$1; shift
  local t="$work/$name.time"
  if ! "${locked[@]}" /usr/bin/time -f '%e %U %S %M' -o "$t" "$@" > "$work/$name.log" 2>&1; then
    echo "run.sh: step '$name' failed: $*" >&2
    tail -n 20 "$work/$name.log" >&2
    exit 1
  fi
  read -r last_wall user sys last_kb < <(tail -n 1 "$t")
  last_cpu=$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')
}

# step NAME GOAL_S GOAL_MIB CMD...: measures CMD, again up to --repeat times when it took under
# 20 s, and appends the row with the best wall time (its CPU and memory beside it).
step() {
  local name=$1 goal_s=$2 goal_mib=$3; shift 3
  echo "run.sh: $name: $*" >&2
  measure "$name" "$@"
  local best_wall=$last_wall best_cpu=$last_cpu best_kb=$last_kb runs=1
  if awk -v w="$last_wall" 'BEGIN { exit !(w < 20) }'; then
    while [ $runs -lt "$repeat" ]; do
      measure "$name" "$@"
      runs=$((runs + 1))
      if awk -v a="$last_wall" -v b="$best_wall" 'BEGIN { exit !(a < b) }'; then
        best_wall=$last_wall best_cpu=$last_cpu best_kb=$last_kb
      fi
    done
  fi
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$name" "$best_wall" "$best_cpu" \
    "$((best_kb / 1024))" "$goal_s" "$goal_mib" "$runs" "$*" >> "$rows"
}

start_load=$(cut -d' ' -f1-3 /proc/loadavg)
ckpt="$work/$model.safetensors"
training="$work/$model-training.safetensors"

step "init-checkpoint" 20 - "$nt" init-checkpoint --model "$model" --seed 0 -o "$ckpt"
# The training-form checkpoint is an input, not a row: one WORK already holds is used again.
if [ ! -f "$training" ]; then
  echo "run.sh: (not a row) the training-form checkpoint" >&2
  measure "init-checkpoint-training" "$nt" init-checkpoint --model "$model" --seed 0 \
    --sie-form training -o "$training"
fi
step "compile" 30 2560 "$nt" compile "$ckpt" --report-count 0 -o "$work/$model.ntb" \
  --json "$work/compile.json"
step "compile-training-form" 40 - "$nt" compile "$training" --report-count 0 \
  -o "$work/$model-training.ntb" --json "$work/compile-training.json"

# The quantization report's own stage time inside a compile that makes it (the demo's compile).
echo "run.sh: quantization-report: the stage_s.quantization_report of a compile" >&2
measure "quantization-report" "$nt" compile "$ckpt" --hw tianjic --strategy anneal \
  --no-baselines -o "$work/$model-report.ntb" --json "$work/compile-report.json"
report_s=$(python3 -c 'import json, sys; print(json.load(open(sys.argv[1]))["stage_s"]["quantization_report"])' \
  "$work/compile-report.json")
printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "quantization-report" "$report_s" - - 15 - 1 \
  "$nt compile $ckpt --hw tianjic --strategy anneal --no-baselines (stage_s.quantization_report)" >> "$rows"

step "simulate" 2 1024 "$nt" simulate "$work/$model.ntb" --synthetic --seed 0 \
  --json "$work/simulate.json"
step "simulate-check" 10 - "$nt" simulate "$work/$model.ntb" --synthetic --seed 0 --check \
  --json "$work/simulate-check.json"
if [ $demo -eq 1 ]; then
  step "demo" 120 - "$nt" demo --out "$work/demo-out" --model "$model"
fi
if [ $ctest -eq 1 ]; then
  step "ctest" 240 - ctest --test-dir "$(cd "$build" && pwd)" -j2 --output-on-failure
fi

machine_cpu=$(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo)
python3 - "$rows" "$json" "$model" "$("$nt" --version | head -n 1)" "$(nproc)" "$machine_cpu" \
  "$start_load" "$(cut -d' ' -f1-3 /proc/loadavg)" "$(date -u +%Y-%m-%dT%H:%M:%SZ)" "$work" <<'EOF'
import json, sys
rows_file, json_file, model, version, cores, cpu, load0, load1, date, work = sys.argv[1:]
rows = []
for line in open(rows_file):
    name, wall, cpu_s, mib, goal_s, goal_mib, runs, command = line.rstrip("\n").split("\t")
    num = lambda v: None if v == "-" else float(v)
    row = {"step": name, "wall_s": num(wall), "cpu_s": num(cpu_s), "peak_mib": num(mib),
           "goal_s": num(goal_s), "goal_mib": num(goal_mib), "runs": int(runs), "command": command}
    row["met"] = row["wall_s"] <= row["goal_s"] and (
        row["goal_mib"] is None or row["peak_mib"] is None or row["peak_mib"] <= row["goal_mib"])
    rows.append(row)
fmt = lambda v, f: "-" if v is None else f.format(v)
goal = lambda r: f"<= {r['goal_s']:g} s" + ("" if r["goal_mib"] is None else
                                           f", <= {r['goal_mib'] / 1024:g} GiB")
table = [("step", "wall s", "CPU s", "peak MiB", "runs", "goal", "met")]
for r in rows:
    table.append((r["step"], fmt(r["wall_s"], "{:.2f}"), fmt(r["cpu_s"], "{:.2f}"),
                  fmt(r["peak_mib"], "{:.0f}"), str(r["runs"]), goal(r), "yes" if r["met"] else "NO"))
widths = [max(len(row[i]) for row in table) for i in range(len(table[0]))]
print(f"neurotile speed, model {model}: {version}")
print(f"machine: {cores} cores, {cpu}; load average {load0} at the start, {load1} at the end")
print(f"date: {date}; wall = best of the runs, CPU = user + sys of that run; outputs in {work}")
for i, row in enumerate(table):
    print("  ".join(c.ljust(w) if j == 0 else c.rjust(w) for j, (c, w) in enumerate(zip(row, widths))))
    if i == 0:
        print("  ".join("-" * w for w in widths))
print("commands:")
for r in rows:
    print(f"  {r['step']}: {r['command']}")
if json_file:
    with open(json_file, "w") as f:
        json.dump({"model": model, "version": version, "cores": int(cores), "cpu": cpu,
                   "load_start": load0, "load_end": load1, "date": date, "rows": rows}, f, indent=1)
        f.write("\n")
EOF
