#!/usr/bin/env bash
# Profiles each step of bench/run.sh and prints the top symbols by self time per step, as
# Markdown tables to paste into docs/performance.md (bench/README.md); names longer than 110
# characters are cut (perf report -i WORK/STEP.perf gives them whole).
#
#   bench/profile.sh [options] [BUILD] [WORK]
#     BUILD          the build folder holding neurotile (default: build)
#     WORK           where checkpoints, binaries and profiles go (default: a new folder under /tmp)
#     --model M      the model (default libero; tiny or small for a quick look)
#     --steps LIST   comma-separated, of init-checkpoint,compile,compile-training-form,
#                    quantization-report,simulate,simulate-check (default: all)
#     --top N        symbols per step (default 15)
#     --tool T       perf or callgrind (default: perf when installed, else callgrind)
#     --lock FILE    run each profiled step under `flock FILE`
#
# perf samples with `perf record -e cpu-clock -g` (a software clock: works where hardware counters
# do not, e.g. in a VM); it needs the Debian package linux-perf. Without it, valgrind's callgrind
# counts instructions instead (package valgrind; 20-100 times slower, but repeatable whatever the
# machine's load). Neither is installed by tools/setup.sh: the README's commands do not need them.
set -euo pipefail

usage() { sed -n '2,19p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

build=build work="" model=libero top=15 tool="" lock=""
steps=init-checkpoint,compile,compile-training-form,quantization-report,simulate,simulate-check
positional=()
while [ $# -gt 0 ]; do
  case "$1" in
    --model) model=${2:?--model needs a name}; shift ;;
    --steps) steps=${2:?--steps needs a list}; shift ;;
    --top) top=${2:?--top needs a count}; shift ;;
    --tool) tool=${2:?--tool needs perf or callgrind}; shift ;;
    --lock) lock=${2:?--lock needs a file}; shift ;;
    -h|--help) usage ;;
    -*) echo "profile.sh: unknown option '$1'" >&2; usage ;;
    *) positional+=("$1") ;;
  esac
  shift
done
[ ${#positional[@]} -le 2 ] || { echo "profile.sh: give at most BUILD and WORK" >&2; usage; }
[ ${#positional[@]} -ge 1 ] && build=${positional[0]}
[ ${#positional[@]} -ge 2 ] && work=${positional[1]}
[[ "$top" =~ ^[1-9][0-9]*$ ]] || { echo "profile.sh: --top must be a positive count, not '$top'" >&2; exit 2; }

nt=$(cd "$build" 2>/dev/null && pwd || true)/neurotile
[ -x "$nt" ] || { echo "profile.sh: no neurotile in '$build': build it first" >&2; exit 2; }
if [ -z "$tool" ]; then
  if command -v perf > /dev/null && perf --version > /dev/null 2>&1; then tool=perf
  elif command -v valgrind > /dev/null; then tool=callgrind
  else
    echo "profile.sh: needs perf (Debian package linux-perf) or valgrind (package valgrind)" >&2
    exit 2
  fi
fi
case "$tool" in
  perf) command -v perf > /dev/null || { echo "profile.sh: --tool perf needs linux-perf" >&2; exit 2; } ;;
  callgrind) command -v valgrind > /dev/null || { echo "profile.sh: --tool callgrind needs valgrind" >&2; exit 2; } ;;
  *) echo "profile.sh: --tool must be perf or callgrind, not '$tool'" >&2; exit 2 ;;
esac
[ -n "$work" ] || work=$(mktemp -d /tmp/neurotile-profile.XXXXXX)
mkdir -p "$work"
work=$(cd "$work" && pwd)
locked=()
[ -n "$lock" ] && locked=(flock "$lock")

ckpt="$work/$model.safetensors"
training="$work/$model-training.safetensors"
binary="$work/$model.ntb"

# The command of each step; a step's inputs are made unprofiled when an earlier step did not.
command_of() {
  case "$1" in
    init-checkpoint) echo "$nt init-checkpoint --model $model --seed 0 -o $ckpt" ;;
    compile) echo "$nt compile $ckpt --report-count 0 -o $binary" ;;
    compile-training-form) echo "$nt compile $training --report-count 0 -o $work/$model-training.ntb" ;;
    quantization-report) echo "$nt compile $ckpt --hw tianjic --strategy anneal --no-baselines -o $work/$model-report.ntb" ;;
    simulate) echo "$nt simulate $binary --synthetic --seed 0" ;;
    simulate-check) echo "$nt simulate $binary --synthetic --seed 0 --check" ;;
    *) echo "profile.sh: unknown step '$1' (see --steps)" >&2; exit 2 ;;
  esac
}
IFS=',' read -r -a step_list <<< "$steps"
for s in "${step_list[@]}"; do command_of "$s" > /dev/null; done

# Unprofiled inputs of the steps asked for.
prepare() {
  echo "profile.sh: (unprofiled) $*" >&2
  "${locked[@]}" "$@" > "$work/prepare.log" 2>&1 || { tail -n 20 "$work/prepare.log" >&2; exit 1; }
}
wants() { [[ ",$steps," == *",$1,"* ]]; }
if ! wants init-checkpoint && [ ! -f "$ckpt" ]; then
  prepare "$nt" init-checkpoint --model "$model" --seed 0 -o "$ckpt"
fi
if wants compile-training-form && [ ! -f "$training" ]; then
  prepare "$nt" init-checkpoint --model "$model" --seed 0 --sie-form training -o "$training"
fi

echo "## Profiles: $("$nt" --version | head -n 1), model $model"
echo
echo "$tool; $(nproc) cores, $(awk -F': ' '/^model name/ { print $2; exit }' /proc/cpuinfo);" \
     "load average $(cut -d' ' -f1-3 /proc/loadavg) at the start; $(date -u +%Y-%m-%dT%H:%M:%SZ)."
for s in "${step_list[@]}"; do
  read -r -a cmd <<< "$(command_of "$s")"
  if [ "$s" = compile ] || [ "$s" = quantization-report ] || [ "$s" = simulate ] || [ "$s" = simulate-check ]; then
    [ "$s" = compile ] || [ -f "$ckpt" ] || prepare "$nt" init-checkpoint --model "$model" --seed 0 -o "$ckpt"
    if [ "$s" != compile ] && [ "$s" != quantization-report ] && [ ! -f "$binary" ]; then
      prepare "$nt" compile "$ckpt" --report-count 0 -o "$binary"
    fi
  fi
  echo "profile.sh: $s: ${cmd[*]}" >&2
  echo
  echo "### $s"
  echo
  echo "\`${cmd[*]#"$work/"}\`"
  echo
  echo "| self % | symbol |"
  echo "|---:|---|"
  if [ "$tool" = perf ]; then
    data="$work/$s.perf"
    "${locked[@]}" perf record -q -e cpu-clock -g -o "$data" -- "${cmd[@]}" > "$work/$s.log" 2>&1 ||
      { echo "profile.sh: step '$s' failed" >&2; tail -n 20 "$work/$s.log" >&2; exit 1; }
    perf report -i "$data" --no-children -g none --sort symbol --stdio 2> /dev/null |
      awk -v top="$top" '/^#/ || NF == 0 || n >= top { next }
        { pct = $1; sub(/^[^]]*\] /, ""); sub(/([ \t]+-)*[ \t]*$/, ""); gsub(/\|/, "\\|")
          if (length($0) > 110) $0 = substr($0, 1, 107) "..."
          printf "| %s | `%s` |\n", pct, $0; n++ }'
  else
    data="$work/$s.callgrind"
    "${locked[@]}" valgrind --tool=callgrind --callgrind-out-file="$data" "${cmd[@]}" \
      > "$work/$s.log" 2>&1 ||
      { echo "profile.sh: step '$s' failed" >&2; tail -n 20 "$work/$s.log" >&2; exit 1; }
    callgrind_annotate --threshold=100 "$data" 2> /dev/null |
      awk -v top="$top" '/^-+$/ { dashes++; next } dashes < 5 || n >= top { next }
        match($0, /\( *[0-9.]+%\)/) { pct = substr($0, RSTART + 1, RLENGTH - 2); sub(/^ +/, "", pct)
          line = substr($0, RSTART + RLENGTH); sub(/^ +/, "", line); sub(/^[^:]*:/, "", line)
          sub(/ \[[^]]*\]$/, "", line); gsub(/\|/, "\\|", line)
          if (length(line) > 110) line = substr(line, 1, 107) "..."
          printf "| %s | `%s` |\n", pct, line; n++ }'
  fi
done
