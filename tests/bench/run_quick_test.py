"""bench/run.sh --quick on the tiny model prints a row for every step with every column filled
and writes the same rows as JSON.

    python3 tests/bench/run_quick_test.py RUN_SH BUILD WORK

Exit 0 when the table and the JSON hold every step and column, 1 otherwise (saying what is
missing).
"""
import json
import os
import subprocess
import sys

STEPS = ["init-checkpoint", "compile", "compile-training-form", "quantization-report",
         "simulate", "simulate-check"]
COLUMNS = ["step", "wall s", "CPU s", "peak MiB", "runs", "goal", "met"]
# The steps /usr/bin/time measures (the quantization report is a stage time from the JSON).
MEASURED = [s for s in STEPS if s != "quantization-report"]


def fail(message, output=""):
    print(f"run_quick_test: {message}")
    if output:
        print(output)
    sys.exit(1)


def main(run_sh, build, work):
    os.makedirs(work, exist_ok=True)
    report = os.path.join(work, "run.json")
    result = subprocess.run(["bash", run_sh, "--quick", "--repeat", "1", build, work,
                             "--json", report], capture_output=True, text=True)
    if result.returncode != 0:
        fail(f"run.sh --quick exited {result.returncode}", result.stdout + result.stderr)
    lines = result.stdout.splitlines()
    header = next((l for l in lines if l.startswith("step ")), None)
    if header is None:
        fail("no table header starting with 'step'", result.stdout)
    for column in COLUMNS:
        if column not in header:
            fail(f"the table has no column '{column}'", result.stdout)
    for label in ["machine:", "date:", "commit"]:
        if label not in result.stdout:
            fail(f"the table's preamble does not give the {label.rstrip(':')}", result.stdout)
    for name in STEPS:
        row = next((l.split() for l in lines if l.split()[:1] == [name]), None)
        if row is None:
            fail(f"no row for step '{name}'", result.stdout)
        if row[-1] not in ("yes", "NO"):
            fail(f"the row of '{name}' does not end with met yes/NO: {row}", result.stdout)
        float(row[1])
    rows = {r["step"]: r for r in json.load(open(report))["rows"]}
    for name in STEPS:
        if name not in rows:
            fail(f"the JSON has no row for step '{name}'")
        r = rows[name]
        if not (isinstance(r["wall_s"], float) and r["wall_s"] >= 0 and r["goal_s"] > 0):
            fail(f"the JSON row of '{name}' lacks its wall time or goal: {r}")
        if name in MEASURED and not (r["cpu_s"] >= 0 and r["peak_mib"] > 0):
            fail(f"the JSON row of '{name}' lacks its CPU time or peak memory: {r}")
    print(f"run_quick_test: {len(STEPS)} steps, {len(COLUMNS)} columns, JSON alike")


if __name__ == "__main__":
    if len(sys.argv) != 4:
        fail("usage: run_quick_test.py RUN_SH BUILD WORK")
    main(*sys.argv[1:])
