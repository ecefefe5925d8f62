"""The fixed-point twin (fixed_point.py) on one observation, alone or against neurotile's C++
fixed-point interpreter (`neurotile eval --stage fixed`), which must agree bit for bit.

Run the twin on graph inputs from a file (the tensors named as the graph's inputs, e.g. an
`eval --dump` of them), like `neurotile eval --stage fixed --dump NAME,... -o OUT`:

    /usr/bin/python3 models/torch/fixed_point_check.py --export tiny-fixed.safetensors \
        --inputs inputs.safetensors [--dump NAME,... -o OUT.safetensors]

Check against neurotile: export the fixed-point graph (`compile --export-quant`), let
`eval --stage fixed --synthetic --seed S --precision f64` dump the graph inputs and every value
compared, feed those inputs to the twin, and require every compared value to be identical (the
same doubles: the same integer codes on the same grids):

    /usr/bin/python3 models/torch/fixed_point_check.py --neurotile build/neurotile \
        --checkpoint tiny.safetensors --weight-bits 8 --seeds 1,2,3 [--values all]
    /usr/bin/python3 models/torch/fixed_point_check.py --neurotile build/neurotile \
        --model tiny --weight-bits 4 --seeds 1,2      # init-checkpoint --model tiny --seed 0

`--values neurons` (default) compares the output of every lif, multispike and wta_topk node and
the graph outputs (the actions); `--values all` every value of the graph. Exit 0 when all are
identical, 1 otherwise, naming each differing value, its count of differing elements and the
first one.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

import fixed_point  # noqa: E402
from safetensors_io import read_safetensors, write_safetensors  # noqa: E402

NEURON_OPS = {"lif", "multispike", "wta_topk"}


def neuron_values(graph):
    """The outputs of every neuron layer (lif, multispike) and WTA, then the graph outputs."""
    names = [n["outputs"][0] for n in graph["nodes"] if n["op"] in NEURON_OPS]
    return names + [o for o in graph["outputs"] if o not in names]


def compared_values(graph, which):
    if which == "all":
        return [v["name"] for v in graph["values"]]
    return neuron_values(graph)


def run_twin(graph, params, inputs, precision="f64", keep=None):
    """fixed_point.run on the graph inputs of `inputs` (arrays by input name), keeping the
    graph outputs and `keep` (None: every value); returns the values and the wall and CPU
    seconds of the forward pass."""
    feed = {name: torch.from_numpy(np.array(inputs[name])) for name in graph["inputs"]}
    wall, cpu = time.perf_counter(), time.process_time()
    with torch.no_grad():
        values = fixed_point.run(graph, params, feed, keep=keep, precision=precision)
    return values, time.perf_counter() - wall, time.process_time() - cpu


def differences(graph, values, reference, names):
    """{name: (differing elements, total, first differing flat index, ours, theirs)} of the
    compared values that are not identical; a value absent on either side is a difference."""
    bad = {}
    for name in names:
        if name not in reference or name not in values:
            bad[name] = ("absent " + ("in neurotile's dump" if name not in reference
                                      else "in the twin"),)
            continue
        a = values[name].numpy().reshape(-1)
        b = np.asarray(reference[name], dtype=np.float64).reshape(-1)
        if a.shape != b.shape:
            bad[name] = (f"shape {a.size} here, {b.size} in neurotile",)
            continue
        diff = np.flatnonzero(a != b)
        if diff.size:
            i = int(diff[0])
            bad[name] = (int(diff.size), int(a.size), i, float(a[i]), float(b[i]))
    return bad


def neurotile_eval(neurotile, checkpoint, seed, weight_bits, names, out, precision="f64"):
    cmd = [neurotile, "eval", checkpoint, "--stage", "fixed", "--synthetic", "--seed", str(seed),
           "--precision", precision, "--dump", ",".join(names), "-o", out]
    if weight_bits:
        cmd += ["--weight-bits", str(weight_bits)]
    wall, usage = time.perf_counter(), resource.getrusage(resource.RUSAGE_CHILDREN)
    done = subprocess.run(cmd, capture_output=True, text=True)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode != 0:
        raise SystemExit(f"neurotile eval failed:\n{' '.join(cmd)}\n{done.stderr}")
    cpu = after.ru_utime - usage.ru_utime + after.ru_stime - usage.ru_stime
    return read_safetensors(out)[0], time.perf_counter() - wall, cpu


def export_graph(neurotile, checkpoint, weight_bits, out):
    cmd = [neurotile, "compile", checkpoint, "--export-quant", out]
    if weight_bits:
        cmd += ["--weight-bits", str(weight_bits)]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"neurotile compile --export-quant failed:\n{' '.join(cmd)}\n"
                         f"{done.stderr}")


def init_checkpoint(neurotile, model, seed, out):
    cmd = [neurotile, "init-checkpoint", "--model", model, "--seed", str(seed), "-o", out]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"init-checkpoint failed:\n{' '.join(cmd)}\n{done.stderr}")


def load_export(path):
    import fixed_point_file  # the export file's reader
    return fixed_point_file.load(path)


def check(args, tmp):
    if not args.checkpoint:
        args.checkpoint = os.path.join(tmp, "model.safetensors")
        init_checkpoint(args.neurotile, args.model, args.init_seed, args.checkpoint)
    export = args.export or os.path.join(tmp, "fixed.safetensors")
    if not args.export:
        export_graph(args.neurotile, args.checkpoint, args.weight_bits, export)
    graph, params = load_export(export)
    names = compared_values(graph, args.values)
    report = {"model": graph["model"], "weight_bits": args.weight_bits,
              "precision": args.precision, "values": args.values,
              "compared_values": len(names), "observations": []}
    ok = True
    for seed in args.seeds:
        dump = os.path.join(tmp, f"seed{seed}.safetensors")
        reference, c_wall, c_cpu = neurotile_eval(args.neurotile, args.checkpoint, seed,
                                                  args.weight_bits,
                                                  list(graph["inputs"]) + names, dump,
                                                  args.precision)
        values, wall, cpu = run_twin(graph, params, reference, args.precision, names)
        bad = differences(graph, values, reference, names)
        elements = sum(int(np.asarray(reference[n]).size) for n in names if n in reference)
        report["observations"].append({
            "seed": seed, "identical": not bad, "elements_compared": elements,
            "differences": {n: list(d) for n, d in bad.items()},
            "twin_forward_s": {"wall": round(wall, 3), "cpu": round(cpu, 3)},
            "neurotile_eval_s": {"wall": round(c_wall, 3), "cpu": round(c_cpu, 3)}})
        ok = ok and not bad
    report["ok"] = ok
    return report


def run_alone(args):
    graph, params = load_export(args.export)
    inputs, _ = read_safetensors(args.inputs)
    values, wall, cpu = run_twin(graph, params, inputs, args.precision, args.dump or [])
    for name in graph["outputs"]:
        print(f"output '{name}' {list(values[name].shape)}:\n{values[name].numpy()}")
    print(f"twin forward pass: {wall:.3f} s wall, {cpu:.3f} s CPU")
    if args.dump:
        missing = [n for n in args.dump if n not in values]
        if missing:
            raise SystemExit(f"--dump names values the graph does not have: {', '.join(missing)}")
        write_safetensors(args.output, {n: values[n].numpy() for n in args.dump},
                          {"format": "neurotile-values-1"})
        print(f"wrote {len(args.dump)} value(s) to {args.output}")
    return 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--export", help="the compile --export-quant file (else made from "
                    "--checkpoint with --neurotile)")
    ap.add_argument("--inputs", help="graph inputs by name (safetensors): run the twin alone")
    ap.add_argument("--precision", choices=["f32", "f64"], default="f64",
                    help="f32 rounds the graph inputs to float32 first, as eval's default "
                    "does (the check passes it to eval too; default f64)")
    ap.add_argument("--dump", type=lambda s: [n for n in s.split(",") if n],
                    help="with --inputs: values to write to -o")
    ap.add_argument("-o", "--output", help="with --dump: the safetensors file")
    ap.add_argument("--neurotile", help="the neurotile binary to check against")
    ap.add_argument("--checkpoint", help="the checkpoint both sides compile")
    ap.add_argument("--model", help="without --checkpoint: init-checkpoint --model MODEL")
    ap.add_argument("--init-seed", type=int, default=0, help="its --seed (default 0)")
    ap.add_argument("--weight-bits", type=int, choices=[4, 8, 16])
    ap.add_argument("--seeds", type=lambda s: [int(x) for x in s.split(",")], default=[1])
    ap.add_argument("--values", choices=["neurons", "all"], default="neurons")
    ap.add_argument("--threads", type=int, default=2, help="torch threads (default 2)")
    ap.add_argument("--json", help="write the report here")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    if args.inputs:
        if not args.export:
            ap.error("--inputs needs --export")
        if args.dump and not args.output:
            ap.error("--dump needs -o FILE.safetensors")
        return run_alone(args)
    if not (args.neurotile and (args.checkpoint or args.model)):
        ap.error("give --inputs (the twin alone) or --neurotile and --checkpoint or --model "
                 "(the check)")
    with tempfile.TemporaryDirectory() as tmp:
        report = check(args, tmp)
    text = json.dumps(report, indent=1)
    print(text)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text)
    return 0 if report["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
