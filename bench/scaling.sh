#!/usr/bin/env bash
# How the steps of bench/run.sh scale: with the thread count (NEUROTILE_THREADS, read by
# ir/kernels/parallel.h; a build that does not read it runs every count alike) and with the
# model (tiny, small, libero): wall seconds, CPU seconds and peak memory of each step beside the
# model's parameters (`neurotile inspect --json`) and the synaptic events of one chunk (the ACs
# and MACs of `simulate --json`), per parameter or per event. Each output is compared across the
# thread counts: the checkpoints and binaries must be the same bytes, the simulations the same
# JSON (bench/README.md).
#
#   bench/scaling.sh [options] [BUILD] [WORK]
#     --models LIST    comma-separated config names (default tiny,small,libero)
#     --threads LIST   comma-separated thread counts (default 1,2)
#     --lock FILE      run each step under `flock FILE`
#     --json FILE      also write the rows as JSON
set -euo pipefail

usage() { sed -n '2,15p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

build=build work="" models=tiny,small,libero threads=1,2 lock="" json=""
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    --models) models=${2:?--models needs a list}; shift ;;
    --threads) threads=${2:?--threads needs a list}; shift ;;
    --lock) lock=${2:?--lock needs a file}; shift ;;
    --json) json=${2:?--json needs a file}; shift ;;
    -h|--help) usage ;;
    -*) echo "scaling.sh: unknown option '$1'" >&2; usage ;;
    *) positional+=("$1") ;;
  esac
  shift
done
[ ${#positional[@]} -le 2 ] || { echo "scaling.sh: give at most BUILD and WORK" >&2; usage; }
[ ${#positional[@]} -ge 1 ] && build=${positional[0]}
[ ${#positional[@]} -ge 2 ] && work=${positional[1]}
nt=$(cd "$build" 2>/dev/null && pwd || true)/neurotile
[ -x "$nt" ] || { echo "scaling.sh: no neurotile in '$build': build it first" >&2; exit 2; }
[ -x /usr/bin/time ] || { echo "scaling.sh: needs /usr/bin/time (Debian package 'time')" >&2; exit 2; }
IFS=',' read -r -a model_list <<< "$models"
IFS=',' read -r -a thread_list <<< "$threads"
for n in "${thread_list[@]}"; do
  [[ "$n" =~ ^[1-9][0-9]*$ ]] || { echo "scaling.sh: thread counts must be positive, not '$n'" >&2; exit 2; }
done
[ -n "$work" ] || work=$(mktemp -d /tmp/neurotile-scaling.XXXXXX)
mkdir -p "$work"
work=$(cd "$work" && pwd)
rows="$work/scaling.tsv"
: > "$rows"
locked=()
[ -n "$lock" ] && locked=(flock "$lock")

# run MODEL THREADS STEP OUTPUT CMD...: times CMD with NEUROTILE_THREADS=THREADS and appends a
# row; OUTPUT is the file compared across thread counts.
run() {
  local model=$1 n=$2 name=$3 output=$4; shift 4
  local t="$work/$model-$name-$n.time"
  echo "scaling.sh: $model, $n threads, $name" >&2
  if ! NEUROTILE_THREADS=$n "${locked[@]}" /usr/bin/time -f '%e %U %S %M' -o "$t" "$@" \
       > "$work/$model-$name-$n.log" 2>&1; then
    echo "scaling.sh: $model $name failed at $n threads: $*" >&2
    tail -n 20 "$work/$model-$name-$n.log" >&2
    exit 1
  fi
  local wall user sys kb
  read -r wall user sys kb < <(tail -n 1 "$t")
  printf '%s\t%s\t%s\t%s\t%s\t%s\t%s\n' "$model" "$n" "$name" "$wall" \
    "$(awk -v u="$user" -v s="$sys" 'BEGIN { printf "%.2f", u + s }')" "$((kb / 1024))" \
    "$output" >> "$rows"
}

for model in "${model_list[@]}"; do
  "$nt" inspect --model "$model" --json "$work/$model-inspect.json" > /dev/null
  for n in "${thread_list[@]}"; do
    d="$work/$model-t$n"
    mkdir -p "$d"
    run "$model" "$n" init-checkpoint "$d/ckpt.safetensors" \
      "$nt" init-checkpoint --model "$model" --seed 0 -o "$d/ckpt.safetensors"
    run "$model" "$n" compile "$d/prog.ntb" \
      "$nt" compile "$d/ckpt.safetensors" --report-count 0 -o "$d/prog.ntb"
    run "$model" "$n" simulate "$d/sim.json" \
      "$nt" simulate "$d/prog.ntb" --synthetic --seed 0 --json "$d/sim.json"
    run "$model" "$n" simulate-check "$d/check.json" \
      "$nt" simulate "$d/prog.ntb" --synthetic --seed 0 --check --json "$d/check.json"
  done
done

python3 - "$rows" "$work" "$json" "$("$nt" --version | head -n 1)" "$(nproc)" \
  "$(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo)" \
  "$(cut -d' ' -f1-3 /proc/loadavg)" "$(date -u +%Y-%m-%dT%H:%M:%SZ)" <<'EOF'
import filecmp, json, sys
rows_file, work, json_file, version, cores, cpu, load, date = sys.argv[1:]
rows = []
for line in open(rows_file):
    model, n, step, wall, cpu_s, mib, output = line.rstrip("\n").split("\t")
    rows.append({"model": model, "threads": int(n), "step": step, "wall_s": float(wall),
                 "cpu_s": float(cpu_s), "peak_mib": int(mib), "output": output})
facts = {}
for r in rows:
    if r["model"] not in facts:
        inspect = json.load(open(f"{work}/{r['model']}-inspect.json"))
        facts[r["model"]] = {"params": inspect["params"]["total"]}
    if r["step"] == "simulate" and "events" not in facts[r["model"]]:
        ops = json.load(open(r["output"]))["ops"]
        facts[r["model"]]["events"] = ops["ac"] + ops["mac"]
first = {}
for r in rows:
    key = (r["model"], r["step"])
    base = first.setdefault(key, r)
    # A simulation's JSON names its binary's path and may carry wall times: compare the rest.
    if r["output"].endswith(".json"):
        strip = lambda d: {k: v for k, v in d.items() if k != "binary" and not k.endswith("_s")}
        r["same_as_first"] = strip(json.load(open(r["output"]))) == strip(json.load(open(base["output"])))
    else:
        r["same_as_first"] = filecmp.cmp(r["output"], base["output"], shallow=False)
    r["speedup"] = base["wall_s"] / r["wall_s"] if r["wall_s"] > 0 else None
    f = facts[r["model"]]
    per, count = ("event", f.get("events")) if r["step"].startswith("simulate") else ("param", f["params"])
    r["ns_per"] = per
    r["ns_per_unit"] = r["wall_s"] * 1e9 / count if count else None
print(f"neurotile scaling: {version}")
print(f"machine: {cores} cores, {cpu}; load average {load} at the end; {date}")
print("threads = NEUROTILE_THREADS; speed-up against the first thread count; same = identical output")
table = [("model", "params", "events/chunk", "step", "threads", "wall s", "CPU s", "peak MiB",
          "speed-up", "ns per", "same")]
for r in rows:
    f = facts[r["model"]]
    table.append((r["model"], f"{f['params'] / 1e6:.3f} M", f"{f.get('events', 0) / 1e6:.1f} M",
                  r["step"], str(r["threads"]), f"{r['wall_s']:.2f}", f"{r['cpu_s']:.2f}",
                  str(r["peak_mib"]), f"{r['speedup']:.2f}",
                  f"{r['ns_per_unit']:.2f}/{r['ns_per']}" if r["ns_per_unit"] else "-",
                  "yes" if r["same_as_first"] else "NO"))
widths = [max(len(t[i]) for t in table) for i in range(len(table[0]))]
for i, t in enumerate(table):
    print("  ".join(c.ljust(w) if j in (0, 3) else c.rjust(w) for j, (c, w) in enumerate(zip(t, widths))))
    if i == 0:
        print("  ".join("-" * w for w in widths))
if json_file:
    with open(json_file, "w") as out:
        json.dump({"version": version, "cores": int(cores), "cpu": cpu, "load_end": load,
                   "date": date, "models": facts, "rows": rows}, out, indent=1)
        out.write("\n")
EOF
