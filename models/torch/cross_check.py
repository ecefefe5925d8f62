"""PyTorch twin vs neurotile's float interpreter (`neurotile eval`) on the same checkpoint and
observation.

float64: end to end, every compared neuron layer's spike trains must be identical, the action
chunk within 1e-9, the SVE output, each SVE layer and each MWSF memory within 1e-9 relative.

float32 (docs/model.md, MWSF: WTA ties make end-to-end float32 chaotic): stage by stage, with torch's
own stage inputs fed to neurotile (`eval --feed`) — the SVE output, Z_text, and each MWSF memory —
every neuron layer's spike agreement must be >= 99.9 %; the end-to-end agreement is reported.

    /usr/bin/python3 models/torch/cross_check.py --neurotile build/neurotile --model tiny \
        --seed 1 --precision f64 [--checkpoint FILE] [--json report.json]

Exit 0 when every check holds, 1 otherwise; the report is printed either way.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import blas_pinning  # noqa: E402,F401  (before torch: the BLAS's threads and kernels)

import numpy as np  # noqa: E402
import torch  # noqa: E402

from safetensors_io import read_safetensors, write_safetensors  # noqa: E402
from spike_vla import build_model  # noqa: E402

INPUTS = ["image_main", "image_wrist", "tokens", "token_types", "attention_mask", "state"]


def neuron_pairs(config):
    """(torch probe name, neurotile value name) of every neuron layer both sides expose."""
    pairs = []
    for i in range(config["sie"]["layers"]):
        for n in ["attention.in_spikes", "attention.q", "attention.k", "attention.v",
                  "attention.ctx_spikes", "intermediate.in_spikes", "output.in_spikes"]:
            pairs.append((f"sie.layer.{i}.{n}", f"sie.layer.{i}.{n}"))
    for i in range(config["mwsf"]["layers"]):
        p = f"mwsf.{i}"
        pairs += [(f"{p}.s_v", f"{p}.q_v.in_sn"), (f"{p}.s_v", f"{p}.v_v.in_sn"),
                  (f"{p}.s_l", f"{p}.k_l.in_sn"), (f"{p}.s_l", f"{p}.v_l.in_sn"),
                  (f"{p}.q_v", f"{p}.q_v.sn"), (f"{p}.v_v", f"{p}.v_v.sn"),
                  (f"{p}.k_l", f"{p}.k_l.sn"), (f"{p}.v_l", f"{p}.v_l.sn"),
                  (f"{p}.wta_v", f"{p}.wta_v"), (f"{p}.wta_l", f"{p}.wta_l"),
                  (f"{p}.ctx_v_sn", f"{p}.ctx_v.sn"), (f"{p}.ctx_l_sn", f"{p}.ctx_l.sn"),
                  (f"{p}.mem_sn", f"{p}.mem.sn")]
    pairs += [("spike_act.p_sn", "spike_act.q.in_sn"), ("spike_act.q", "spike_act.q.sn"),
              ("spike_act.s_m", "spike_act.k.in_sn"), ("spike_act.s_m", "spike_act.v.in_sn"),
              ("spike_act.k", "spike_act.k.sn"), ("spike_act.v", "spike_act.v.sn"),
              ("spike_act.wta", "spike_act.wta"), ("spike_act.out_sn", "spike_act.out.sn")]
    return pairs


def real_pairs(config):
    """(torch name, neurotile name) of real-valued stage outputs compared to 1e-9 relative."""
    views = ["main", "wrist"][: config["sve"]["views"]]
    pairs = []
    for v, view in enumerate(views):
        for layer in config["sve"]["layers"]:
            suffix = "encode_bn" if layer["type"] == "downsample" else "out"
            pairs.append((f"sve.view{v}.{layer['name']}", f"sve.{view}.{layer['name']}.{suffix}"))
    pairs += [("z_v", "z_v"), ("sie.z_text", "sie.z_text"), ("z_l", "z_l"), ("z_s", "z_s")]
    pairs += [(f"mwsf.{i}.m", f"mwsf.{i}.m") for i in range(config["mwsf"]["layers"])]
    pairs.append(("spike_act", "actions"))
    return pairs


def sve_output(config, view):
    last = config["sve"]["layers"][-1]
    suffix = "encode_bn" if last["type"] == "downsample" else "out"
    return f"sve.{view}.{last['name']}.{suffix}"


def run_eval(neurotile, checkpoint, seed, precision, dump_names, dump_path, feeds=()):
    cmd = [neurotile, "eval", checkpoint, "--synthetic", "--seed", str(seed), "--precision",
           precision, "--dump", ",".join(dump_names), "-o", dump_path]
    for name, path in feeds:
        cmd += ["--feed", f"{name}={path}"]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"neurotile eval failed:\n{' '.join(cmd)}\n{done.stderr}")
    tensors, _ = read_safetensors(dump_path)
    return tensors


def observation_from(dump, config):
    views = ["image_main", "image_wrist"][: config["sve"]["views"]]
    return {"images": [dump[v] for v in views],
            "input_ids": dump["tokens"].astype(np.int64),
            "token_type_ids": dump["token_types"].astype(np.int64),
            "attention_mask": dump["attention_mask"],
            "state": dump["state"]}


def as_array(x):
    return x.detach().cpu().numpy() if torch.is_tensor(x) else np.asarray(x)


def compare(config, torch_values, ours, exact_limit):
    """Spike agreement per neuron pair, relative error per real pair, and the pairs one side
    lacks ("torch name -> neurotile name", each a failure: nothing is skipped silently)."""
    missing = []

    def both(t_name, n_name):
        if t_name in torch_values and n_name in ours:
            return True
        side = "torch" if t_name not in torch_values else "neurotile"
        missing.append(f"{t_name} -> {n_name} (absent in {side})")
        return False

    spikes = {}
    for t_name, n_name in neuron_pairs(config):
        if not both(t_name, n_name):
            continue
        a = as_array(torch_values[t_name]).astype(np.float64).reshape(-1)
        b = ours[n_name].astype(np.float64).reshape(-1)
        if a.size != b.size:
            raise SystemExit(f"{t_name} has {a.size} elements in torch, {n_name} {b.size} here")
        spikes[n_name] = float(np.mean(a == b))
    reals = {}
    for t_name, n_name in real_pairs(config):
        if not both(t_name, n_name):
            continue
        a = as_array(torch_values[t_name]).astype(np.float64).reshape(-1)
        b = ours[n_name].astype(np.float64).reshape(-1)
        scale = max(float(np.max(np.abs(a))), 1e-30)
        reals[n_name] = float(np.max(np.abs(a - b)) / scale) if a.size else 0.0
    return spikes, reals, missing


def fail_on_missing(missing, what):
    """Exit 1 naming every pair one side lacks."""
    if missing:
        lines = "\n  ".join(missing)
        print(f"{len(missing)} compared pairs missing ({what}):\n  {lines}", file=sys.stderr)
        raise SystemExit(1)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--neurotile", required=True)
    ap.add_argument("--model", required=True, help="config name, for init-checkpoint")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--precision", choices=["f32", "f64"], default="f64")
    ap.add_argument("--sie-form", choices=["fused", "training"], default="training")
    ap.add_argument("--checkpoint", help="use this checkpoint instead of a synthetic one")
    ap.add_argument("--json", help="write the report here")
    args = ap.parse_args(argv)
    torch.set_num_threads(2)

    with tempfile.TemporaryDirectory() as tmp:
        ckpt = args.checkpoint or os.path.join(tmp, "model.safetensors")
        if not args.checkpoint:
            done = subprocess.run([args.neurotile, "init-checkpoint", "--model", args.model,
                                   "--seed", str(args.seed), "--sie-form", args.sie_form,
                                   "-o", ckpt], capture_output=True, text=True)
            if done.returncode != 0:
                raise SystemExit(f"init-checkpoint failed:\n{done.stderr}")
        state, meta = read_safetensors(ckpt)
        config = json.loads(meta["config"])
        views = ["main", "wrist"][: config["sve"]["views"]]
        names = sorted({n for _, n in neuron_pairs(config)} | {n for _, n in real_pairs(config)})
        inputs = [i for i in INPUTS if i != "image_wrist" or len(views) == 2]
        ours = run_eval(args.neurotile, ckpt, args.seed, args.precision, names + inputs,
                        os.path.join(tmp, "ours.safetensors"))

        dtype = "float64" if args.precision == "f64" else "float32"
        model = build_model(config, {k: torch.from_numpy(np.array(v)) for k, v in state.items()},
                            precision=dtype)
        with torch.no_grad():
            _, values = model(observation_from(ours, config), return_intermediates=True)
        spikes, reals, missing = compare(config, values, ours, None)
        fail_on_missing(missing, "end to end")
        report = {"model": config["name"], "seed": args.seed, "precision": args.precision,
                  "end_to_end": {"spike_agreement_min": min(spikes.values()),
                                 "spike_agreement_by_layer": spikes, "relative_error": reals}}
        ok = True
        if args.precision == "f64":
            bad_spikes = {n: a for n, a in spikes.items() if a != 1.0}
            bad_reals = {n: e for n, e in reals.items() if e > 1e-9}
            ok = not bad_spikes and not bad_reals
            report["failures"] = {"spikes": bad_spikes, "reals": bad_reals}
        else:
            # Teacher forcing: each stage gets torch's own input.
            feed_values = {sve_output(config, v): values[f"sve.view{i}"] for i, v in enumerate(views)}
            feed_values["sie.z_text"] = values["sie.z_text"]
            for i in range(config["mwsf"]["layers"] - 1):
                feed_values[f"mwsf.{i}.m"] = values[f"mwsf.{i}.m"]
            feeds = []
            for name, value in feed_values.items():
                path = os.path.join(tmp, f"feed-{name}.safetensors")
                write_safetensors(path, {name: as_array(value).astype(np.float32)})
                feeds.append((name, path))
            fed = run_eval(args.neurotile, ckpt, args.seed, args.precision, names + inputs,
                           os.path.join(tmp, "fed.safetensors"), feeds)
            tf_spikes, tf_reals, tf_missing = compare(config, values, fed, None)
            fail_on_missing(tf_missing, "teacher forced")
            fed_names = set(feed_values)
            tf_spikes = {n: a for n, a in tf_spikes.items() if n not in fed_names}
            report["teacher_forced"] = {"spike_agreement_min": min(tf_spikes.values()),
                                        "spike_agreement_by_layer": tf_spikes,
                                        "relative_error": {n: e for n, e in tf_reals.items()
                                                           if n not in fed_names}}
            bad = {n: a for n, a in tf_spikes.items() if a < 0.999}
            ok = not bad
            report["failures"] = {"spikes": bad}
        report["ok"] = ok

    summary = {k: v for k, v in report.items() if k not in ("end_to_end", "teacher_forced")}
    summary["end_to_end_spike_agreement_min"] = report["end_to_end"]["spike_agreement_min"]
    summary["end_to_end_max_relative_error"] = max(report["end_to_end"]["relative_error"].values())
    if "teacher_forced" in report:
        summary["teacher_forced_spike_agreement_min"] = report["teacher_forced"]["spike_agreement_min"]
    print(json.dumps(summary, indent=2))
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=2)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
