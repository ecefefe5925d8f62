#!/usr/bin/env bash
# Runs one libFuzzer target of fuzz/ (docs/reliability.md).
#
#   tools/fuzz.sh TARGET SECONDS [libFuzzer args...]   fuzz TARGET for SECONDS
#   tools/fuzz.sh --list                               the targets (fuzz/<name>_fuzz.cpp)
#
# Configures and builds build-fuzz (clang-14, -DNEUROTILE_FUZZ=ON) when needed, writes the seeds
# (fuzz_make_seeds) into build-fuzz/fuzz-seeds/TARGET, and fuzzes with the working corpus
# build-fuzz/corpus/TARGET (kept between runs; new inputs are added there). Exits non-zero on a
# finding (crash, sanitizer report, uncaught exception, timeout, out of memory), the reproducer
# left in build-fuzz/findings/TARGET/. Extra arguments go to libFuzzer after the defaults, so
# they win (e.g. -runs=1000000, -jobs=1). BUILD_DIR overrides build-fuzz.
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build-fuzz}"

targets() {
  for f in "$root"/fuzz/*_fuzz.cpp; do
    basename "$f" _fuzz.cpp
  done
}

usage() {
  echo "usage: $0 TARGET SECONDS [libFuzzer args...] | $0 --list" >&2
  echo "targets: $(targets | tr '\n' ' ')" >&2
  exit 2
}

if [ "${1:-}" = "--list" ]; then
  targets
  exit 0
fi
[ $# -ge 2 ] || usage
target="$1"
seconds="$2"
shift 2
[ -f "$root/fuzz/${target}_fuzz.cpp" ] || { echo "fuzz.sh: no target '$target' (fuzz/${target}_fuzz.cpp)" >&2; usage; }
[[ "$seconds" =~ ^[0-9]+$ ]] || { echo "fuzz.sh: SECONDS must be a whole number, not '$seconds'" >&2; usage; }

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release -DNEUROTILE_FUZZ=ON \
    -DCMAKE_C_COMPILER=clang-14 -DCMAKE_CXX_COMPILER=clang++-14
fi
cmake --build "$build" -j2 --target "${target}_fuzz" fuzz_make_seeds

seeds="$build/fuzz-seeds/$target"
corpus="$build/corpus/$target"
findings="$build/findings/$target"
mkdir -p "$corpus" "$findings"
# Leaks are findings too; a UBSan report stops the run like an ASan one.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"
"$build/fuzz/fuzz_make_seeds" "$build/fuzz-seeds" "$target"
regressions=()
[ -d "$root/fuzz/regressions/$target" ] && regressions=("$root/fuzz/regressions/$target")

echo "fuzz.sh: $target for ${seconds} s; corpus $corpus, findings in $findings"
status=0
"$build/fuzz/${target}_fuzz" "$corpus" "$seeds" "${regressions[@]}" \
  -max_total_time="$seconds" -rss_limit_mb=2048 -timeout=10 -print_final_stats=1 \
  -artifact_prefix="$findings/" "$@" || status=$?
if [ "$status" -ne 0 ]; then
  echo "fuzz.sh: $target found a problem (exit $status); reproducer(s) in $findings:" >&2
  ls -l "$findings" >&2
  echo "replay one: $build/fuzz/${target}_fuzz FILE" >&2
fi
exit "$status"
