"""Quantization-aware fine-tuning of the 8-bit fixed-point tiny model (qat.py), a worked example:
the float model's action chunks distilled into the chip's on synthetic observations.

    /usr/bin/python3 models/torch/qat_tiny.py --neurotile build/neurotile [--steps 40]
        [--lr 1e-3] [--train ^spike_act] [--train-seeds 1-16] [--test-seeds 101-116]
        [--json out.json] [--export-tuned tuned.safetensors]

neurotile makes everything both sides start from: the checkpoint (`init-checkpoint --model tiny
--seed 0`, or --checkpoint), its fixed-point export (`compile --export-quant`), and per seeded
synthetic observation the graph inputs and the chip's action chunk (`eval --stage fixed
--precision f64`) and the float model's (`eval --stage float --precision f64`: the float graph
after the pass pipeline, which models/torch/cross_check.py checks against the float twin
spike_vla.py). Training minimises the mean squared difference of the chip's actions (QatModel:
the exact forward, surrogate gradients) from the float ones, Adam, a fixed order of the training
observations; by default only the action head's synapses (spike_act.*) are trained: fine-tuning
every layer at these step counts flips spikes upstream and the held-out error grows
(docs/quantization-aware-training.md). Before and after, the exact twin (fixed_point.run,
bit-exact with the chip) runs on the held-out observations; the table gives the action MAE
against the float model.
"""
import argparse
import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402
import torch  # noqa: E402

import fixed_point  # noqa: E402
import fixed_point_file  # noqa: E402
import qat  # noqa: E402
from fixed_point_check import export_graph, init_checkpoint, neurotile_eval  # noqa: E402
from safetensors_io import read_safetensors  # noqa: E402


def seeds(text):
    """"1-16" or "1,2,5"."""
    out = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        elif part:
            out.append(int(part))
    return out


def observation(neurotile, checkpoint, graph, seed, weight_bits, tmp):
    """(graph inputs, the chip's actions, the float model's actions) of synthetic observation
    `seed`, all from neurotile's eval in f64."""
    fixed, _, _ = neurotile_eval(neurotile, checkpoint, seed, weight_bits,
                                 list(graph["inputs"]) + ["actions"],
                                 os.path.join(tmp, f"fixed{seed}.safetensors"))
    out = os.path.join(tmp, f"float{seed}.safetensors")
    cmd = [neurotile, "eval", checkpoint, "--stage", "float", "--synthetic", "--seed", str(seed),
           "--precision", "f64", "--dump", "actions", "-o", out]
    done = subprocess.run(cmd, capture_output=True, text=True)
    if done.returncode != 0:
        raise SystemExit(f"neurotile eval failed:\n{' '.join(cmd)}\n{done.stderr}")
    feed = {n: torch.from_numpy(np.array(fixed[n])) for n in graph["inputs"]}
    return (feed, torch.from_numpy(np.array(fixed["actions"])),
            torch.from_numpy(np.array(read_safetensors(out)[0]["actions"])))


def chip_mae(graph, params, data):
    """The exact twin's (the chip's) action MAE against the float model, per observation."""
    out = []
    with torch.no_grad():
        for feed, _, target in data:
            actions = fixed_point.run(graph, params, feed, keep=[])["actions"]
            out.append(float((actions - target).abs().mean()))
    return out


def distillation_loss(model, data):
    """Mean over the observations of the mean squared action difference; backward per
    observation (one graph in memory at a time). Returns the loss before the step."""
    total = 0.0
    for feed, _, target in data:
        actions = model(feed, keep=[])["actions"]
        loss = ((actions - target) ** 2).mean() / len(data)
        loss.backward()
        total += float(loss)
    return total


def fine_tune(model, train, steps, lr, batch, train_pattern=None, log=print):
    """Adam on the weights and biases of the synaptic nodes matching train_pattern (all by
    default), `batch` training observations per step in a fixed cyclic order. Returns the
    per-step losses and seconds."""
    chosen = [n for n in model.synaptic_nodes()
              if not train_pattern or re.search(train_pattern, n)]
    trained = [p for n in chosen for p in model.node_parameters(n)]
    for p in model.parameters():
        p.requires_grad_(False)
    for p in trained:
        p.requires_grad_(True)
    opt = torch.optim.Adam(trained, lr=lr)
    history = []
    for step in range(steps):
        part = [train[(step * batch + i) % len(train)] for i in range(batch)]
        t = time.perf_counter()
        opt.zero_grad()
        loss = distillation_loss(model, part)
        opt.step()
        history.append({"step": step, "loss": loss, "seconds": time.perf_counter() - t})
        log(f"step {step:3d}  loss {loss:.6f}  {history[-1]['seconds']:.2f} s")
    return history, chosen


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--neurotile", required=True, help="the neurotile binary")
    ap.add_argument("--checkpoint", help="tiny checkpoint (default: init-checkpoint --model tiny "
                    "--seed 0)")
    ap.add_argument("--weight-bits", type=int, default=8, choices=[4, 8, 16])
    ap.add_argument("--train-seeds", type=seeds, default=seeds("1-16"))
    ap.add_argument("--test-seeds", type=seeds, default=seeds("101-116"))
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--batch", type=int, default=4, help="training observations per step")
    ap.add_argument("--lr", type=float, default=1e-3)
    ap.add_argument("--train", default="^spike_act", help="regex: fine-tune only the "
                    "conv2d/linear nodes whose name matches (default ^spike_act, the action "
                    "head; '' for all)")
    ap.add_argument("--export-tuned", help="write the fine-tuned fixed-point export here "
                    "(FILE.safetensors: `neurotile compile CKPT --import-quant FILE` compiles it)")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--json", help="write the report here")
    args = ap.parse_args(argv)
    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    with tempfile.TemporaryDirectory() as tmp:
        checkpoint = args.checkpoint or os.path.join(tmp, "tiny.safetensors")
        if not args.checkpoint:
            init_checkpoint(args.neurotile, "tiny", 0, checkpoint)
        export = os.path.join(tmp, "fixed.safetensors")
        export_graph(args.neurotile, checkpoint, args.weight_bits, export)
        graph, params = fixed_point_file.load(export)
        data = {}
        for s in sorted(set(args.train_seeds) | set(args.test_seeds)):
            data[s] = observation(args.neurotile, checkpoint, graph, s, args.weight_bits, tmp)
        run(args, graph, params, data, export)
    return 0


def run(args, graph, params, data, export):
    train = [data[s] for s in args.train_seeds]
    test = [data[s] for s in args.test_seeds]
    # the twin is the chip: check it on every observation before relying on it
    with torch.no_grad():
        for s, (feed, chip, _) in data.items():
            if not torch.equal(fixed_point.run(graph, params, feed, keep=[])["actions"], chip):
                raise SystemExit(f"the twin's actions differ from neurotile's on seed {s}")
    model = qat.QatModel(graph, params)
    before_test, before_train = chip_mae(graph, params, test), chip_mae(graph, params, train)
    history, chosen = fine_tune(model, train, args.steps, args.lr, args.batch, args.train)
    tuned_graph, tuned_params = model.fixed_point_graph()
    after_test, after_train = chip_mae(tuned_graph, tuned_params, test), \
        chip_mae(tuned_graph, tuned_params, train)
    changed = sum(int((model.codes(n)["weight"] != params[model.nodes[n].params["weight"]]
                       .to(torch.float64)).sum()) for n in model.synaptic_nodes())
    total = sum(int(params[model.nodes[n].params["weight"]].numel())
                for n in model.synaptic_nodes())
    step_s = [h["seconds"] / args.batch for h in history]
    report = {
        "model": graph["model"], "weight_bits": args.weight_bits, "steps": args.steps,
        "batch": args.batch, "lr": args.lr, "trained_nodes": len(chosen),
        "train_seeds": args.train_seeds, "test_seeds": args.test_seeds,
        "mae_test": {"before": float(np.mean(before_test)), "after": float(np.mean(after_test)),
                     "before_per_obs": before_test, "after_per_obs": after_test},
        "mae_train": {"before": float(np.mean(before_train)),
                      "after": float(np.mean(after_train))},
        "weight_codes_changed": changed, "weight_codes": total,
        "seconds_per_observation_step": {"median": float(np.median(step_s))},
        "losses": [h["loss"] for h in history],
        "machine": platform.processor() or platform.machine(), "threads": args.threads,
    }
    print(f"\n{'action MAE vs float':<26}{'before':>10}{'after':>10}")
    print(f"{'held-out (%d obs)' % len(test):<26}{report['mae_test']['before']:>10.5f}"
          f"{report['mae_test']['after']:>10.5f}")
    print(f"{'training (%d obs)' % len(train):<26}{report['mae_train']['before']:>10.5f}"
          f"{report['mae_train']['after']:>10.5f}")
    print(f"weight codes changed: {changed} of {total}; "
          f"{report['seconds_per_observation_step']['median']:.2f} s per observation and step")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(report, f, indent=1)
    if args.export_tuned:
        qat.write_export(model, export, args.export_tuned)
        print(f"wrote the fine-tuned export to {args.export_tuned}")


if __name__ == "__main__":
    sys.exit(main())
