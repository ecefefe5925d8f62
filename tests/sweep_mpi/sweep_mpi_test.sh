#!/usr/bin/env bash
# sweep::run_points_mpi over 3 ranks of mpirun on this machine, against the serial run_points, with
# the fake points of sweep_mpi_points.cpp. One case per call:
#   matches_serial                   the lines, sorted, are the serial run's bytes; every point
#                                    once; rank 0 runs none; the slow point does not hold back
#                                    the others (its worker runs fewer of them); the workers'
#                                    reports reach rank 0; one rank without mpirun runs them all
#                                    itself
#   killed_worker_keeps_finished_lines  a worker killed at point 5: mpirun ends non-zero, the
#                                    lines written are whole serial lines, each once; a rerun
#                                    runs only the missing points and completes the results
#   worker_exception_stops_job       run_point throws at point 4 on a worker, then at every point
#                                    on both: the job ends non-zero with the message once, from
#                                    rank 0
#   coordinator_error_before_points  rank 0 cannot open the results file: the job ends
#                                    non-zero with its message, the workers do not wait
#   one_rank_of_a_larger_launch_refused  a process that srun says is one of 4 but that MPI sees
#                                    alone refuses to run, naming the fix
#   worker_error_before_points       rank 2 throws before the points are shared out: no more
#                                    points are handed out, the job ends non-zero with its
#                                    message and rank 0's
# Usage: sweep_mpi_test.sh CASE PROGRAM MPIEXEC DIR
set -euo pipefail
case_name=$1
program=$2
mpiexec=$3
dir=$4
count=16
rm -rf "$dir"
mkdir -p "$dir"

fail() {
  echo "FAIL ($case_name): $*" >&2
  exit 1
}

# mpirun with 3 ranks; a hang shows as status 124.
mpirun3() {
  timeout 30 "$mpiexec" --oversubscribe -n 3 "$@"
}

# The serial reference: every point's line, sorted.
"$program" "$dir/serial.jsonl" "$count" --serial
[ "$(wc -l < "$dir/serial.jsonl")" -eq "$count" ] || fail "the serial run wrote no $count lines"
LC_ALL=C sort "$dir/serial.jsonl" > "$dir/serial.sorted"

# Every line of FILE is a whole line of the serial run, none twice, and FILE ends with a newline.
expect_serial_lines_only() {
  local file=$1
  [ ! -s "$file" ] || [ "$(tail -c 1 "$file" | od -An -c | tr -d ' ')" = '\n' ] \
    || fail "$file ends in a torn line"
  LC_ALL=C sort "$file" > "$file.sorted"
  [ -z "$(LC_ALL=C uniq -d "$file.sorted")" ] || fail "$file holds a point twice"
  [ -z "$(LC_ALL=C comm -23 "$file.sorted" "$dir/serial.sorted")" ] \
    || fail "$file holds a line the serial run does not"
}

# The index of every line of FILE, one a line.
indices() {
  sed -E 's/^\{"index":([0-9]+),.*/\1/' "$1"
}

case $case_name in
  matches_serial)
    mkdir -p "$dir/ranks"
    SWEEP_MPI_TEST_RANKS_DIR=$dir/ranks mpirun3 "$program" "$dir/mpi.jsonl" "$count" \
      > "$dir/stdout" || fail "mpirun ended with status $?"
    LC_ALL=C sort "$dir/mpi.jsonl" | cmp - "$dir/serial.sorted" \
      || fail "the sorted lines differ from the serial run's"
    [ ! -e "$dir/ranks/rank-0.txt" ] || fail "rank 0 ran points"
    slow=$(grep -lx 0 "$dir"/ranks/rank-*.txt) || fail "no worker ran point 0"
    other=$(ls "$dir"/ranks/rank-*.txt | grep -v "$slow") || fail "only one worker ran points"
    [ "$(wc -l < "$slow")" -lt "$(wc -l < "$other")" ] \
      || fail "the worker of the slow point 0 ran as many points as the other"
    # The workers' reports reach rank 0, by rank.
    grep -qx "ran: $(wc -l < "$dir/ranks/rank-1.txt") $(wc -l < "$dir/ranks/rank-2.txt")" \
      "$dir/stdout" || fail "rank 0 has not the workers' reports: $(cat "$dir/stdout")"
    "$program" "$dir/one-rank.jsonl" "$count" > "$dir/stdout"
    grep -qx "ran: $count" "$dir/stdout" || fail "one rank does not report its $count points"
    cmp "$dir/one-rank.jsonl" "$dir/serial.jsonl" || fail "one rank differs from run_points"
    ;;
  killed_worker_keeps_finished_lines)
    status=0
    SWEEP_MPI_TEST_KILL_AT=5 mpirun3 "$program" "$dir/mpi.jsonl" "$count" || status=$?
    [ "$status" -ne 124 ] || fail "the job hung after a worker was killed"
    [ "$status" -ne 0 ] || fail "mpirun ended with status 0 after a worker was killed"
    expect_serial_lines_only "$dir/mpi.jsonl"
    ! indices "$dir/mpi.jsonl" | grep -qx 5 || fail "the killed point 5 has a line"
    [ -s "$dir/mpi.jsonl" ] || fail "no finished line was kept"
    echo "killed at point 5: mpirun status $status, $(wc -l < "$dir/mpi.jsonl") lines kept"
    kept=$(wc -l < "$dir/mpi.jsonl")
    mpirun3 "$program" "$dir/mpi.jsonl" "$count" > "$dir/stdout" \
      || fail "the rerun ended with status $?"
    ran=$(sed -nE 's/^ran: ([0-9]+) ([0-9]+)$/\1 + \2/p' "$dir/stdout")
    [ -n "$ran" ] && [ $((ran)) -eq $((count - kept)) ] \
      || fail "the rerun ran other than the $((count - kept)) missing points: $(cat "$dir/stdout")"
    LC_ALL=C sort "$dir/mpi.jsonl" | cmp - "$dir/serial.sorted" \
      || fail "the rerun's results differ from the serial run's"
    ;;
  worker_exception_stops_job)
    status=0
    SWEEP_MPI_TEST_THROW_AT=4 mpirun3 "$program" "$dir/mpi.jsonl" "$count" 2> "$dir/stderr" \
      || status=$?
    cat "$dir/stderr" >&2
    [ "$status" -ne 124 ] || fail "the job hung after run_point threw"
    [ "$status" -ne 0 ] || fail "mpirun ended with status 0 after run_point threw"
    [ "$(grep -c 'sweep_mpi_points: error: point 4: the fake point failed$' "$dir/stderr")" \
      -eq 1 ] \
      || fail "the message is not on standard error exactly once"
    expect_serial_lines_only "$dir/mpi.jsonl"
    ! indices "$dir/mpi.jsonl" | grep -qx 4 || fail "the failed point 4 has a line"
    # Every point throws on every worker at once: still one message, no line.
    status=0
    SWEEP_MPI_TEST_THROW_AT=every mpirun3 "$program" "$dir/every.jsonl" "$count" \
      2> "$dir/stderr" || status=$?
    cat "$dir/stderr" >&2
    [ "$status" -ne 124 ] || fail "the job hung after every run_point threw"
    [ "$status" -ne 0 ] || fail "mpirun ended with status 0 after every run_point threw"
    [ "$(grep -c 'sweep_mpi_points: error: point [0-9]*: the fake point failed$' "$dir/stderr")" \
      -eq 1 ] || fail "the message of a sweep failing everywhere is not there exactly once"
    [ ! -s "$dir/every.jsonl" ] || fail "a sweep failing at every point wrote lines"
    ;;
  coordinator_error_before_points)
    status=0
    mpirun3 "$program" "$dir/missing/mpi.jsonl" "$count" 2> "$dir/stderr" || status=$?
    cat "$dir/stderr" >&2
    [ "$status" -ne 124 ] || fail "the workers waited for a rank 0 that had stopped"
    [ "$status" -ne 0 ] || fail "mpirun ended with status 0 after rank 0 failed"
    grep -q "error: cannot open the results file $dir/missing/mpi.jsonl" "$dir/stderr" \
      || fail "rank 0's message is not on standard error"
    ;;
  worker_error_before_points)
    status=0
    SWEEP_MPI_TEST_SETUP_FAILS_ON=2 mpirun3 "$program" "$dir/mpi.jsonl" "$count" \
      2> "$dir/stderr" || status=$?
    cat "$dir/stderr" >&2
    [ "$status" -ne 124 ] || fail "rank 0 waited for a worker that had stopped"
    [ "$status" -ne 0 ] || fail "mpirun ended with status 0 after a worker failed"
    grep -q "error: rank 2: the fake setup failed" "$dir/stderr" \
      || fail "rank 2's message is missing"
    grep -q "error: rank 2 of the MPI job stopped with an error before running any point" \
      "$dir/stderr" || fail "rank 0 does not say which rank stopped"
    # Rank 1 may have been handed a point before rank 2's failure reached rank 0: its line is kept.
    expect_serial_lines_only "$dir/mpi.jsonl"
    [ "$(wc -l < "$dir/mpi.jsonl")" -le 1 ] || fail "points were handed out after a worker failed"
    ;;
  one_rank_of_a_larger_launch_refused)
    status=0
    SLURM_STEP_NUM_TASKS=4 "$program" "$dir/alone.jsonl" "$count" 2> "$dir/stderr" || status=$?
    cat "$dir/stderr" >&2
    [ "$status" -ne 0 ] || fail "a process of a launch MPI does not see ran"
    grep -q "the launcher started 4 processes, but MPI sees each as a job of one rank" \
      "$dir/stderr" || fail "the refusal does not say why"
    [ ! -e "$dir/alone.jsonl" ] || fail "the refused process wrote its results file"
    ;;
  *)
    fail "no such case"
    ;;
esac
rm -rf "$dir"
