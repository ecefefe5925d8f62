"""Writes a twin checkpoint as safetensors, with the config in __metadata__.

  /usr/bin/python3 models/torch/export.py --model models/tiny.json --init-seed 7 -o tiny.safetensors
  /usr/bin/python3 models/torch/export.py --model models/tiny.json --from-state-dict sd.pt -o tiny.safetensors

--init-seed: seeded synthetic weights with calibrated BN statistics (synthetic.py); --raw-init
skips the calibration and keeps PyTorch's default initialisation under that seed.
--from-state-dict: a state_dict saved by torch.save (or a dict holding one under "state_dict" or
"model"), checked key by key and shape by shape against the twin for --model.
--sie-fused: write the SmoothSpike part in the fused inference form (fuse.py).
__metadata__: {"format": "neurotile-vla-1", "config": <the config file's JSON text>}.
"""
import argparse
import os
import sys

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from fuse import fuse_sie_state_dict, sie_prefix_of  # noqa: E402
from safetensors_io import write_safetensors  # noqa: E402
from spike_vla import build_model, is_fused_sie_state_dict, load_config, sie_prefix  # noqa: E402
from synthetic import init_synthetic  # noqa: E402

FORMAT = "neurotile-vla-1"


def unwrap_state_dict(obj, path):
    if isinstance(obj, dict) and "state_dict" in obj and isinstance(obj["state_dict"], dict):
        obj = obj["state_dict"]
    elif isinstance(obj, dict) and "model" in obj and isinstance(obj["model"], dict):
        obj = obj["model"]
    if not isinstance(obj, dict) or not all(isinstance(v, torch.Tensor) for v in obj.values()):
        raise SystemExit(f"{path}: expected a state_dict (a dict of name -> tensor) saved by torch.save")
    return obj


def export_state_dict(state_dict, config_text, path):
    """Writes `state_dict` (name -> tensor) and the config text; float tensors as float32."""
    tensors = {k: (v.detach().to(torch.float32) if torch.is_floating_point(v) else v.detach())
               for k, v in state_dict.items()}
    write_safetensors(path, tensors, {"format": FORMAT, "config": config_text})
    return tensors


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--model", required=True, help="model config, models/*.json")
    src = ap.add_mutually_exclusive_group(required=True)
    src.add_argument("--init-seed", type=int, help="synthetic weights from this seed")
    src.add_argument("--from-state-dict", metavar="FILE.pt", help="a state_dict saved by torch.save")
    ap.add_argument("--raw-init", action="store_true", help="with --init-seed: PyTorch default init, no calibration")
    ap.add_argument("--calibration-observations", type=int, default=4)
    ap.add_argument("--sie-fused", action="store_true", help="write SmoothSpike in the fused inference form")
    ap.add_argument("-o", "--output", required=True)
    args = ap.parse_args(argv)

    config, config_text = load_config(args.model)
    if args.init_seed is not None:
        torch.manual_seed(args.init_seed)
        model = build_model(config, sie_fused=False)
        if not args.raw_init:
            init_synthetic(model, config, args.init_seed, args.calibration_observations)
        state_dict = model.state_dict()
    else:
        state_dict = unwrap_state_dict(torch.load(args.from_state_dict, map_location="cpu"), args.from_state_dict)
        build_model(config, state_dict=state_dict)  # validates every key and shape
    if args.sie_fused and "sie" in config:
        if not is_fused_sie_state_dict(state_dict, sie_prefix(config)):
            state_dict = fuse_sie_state_dict(state_dict, sie_prefix_of(state_dict))
    tensors = export_state_dict(state_dict, config_text, args.output)
    print(f"wrote {args.output}: {len(tensors)} tensors, config '{config.get('name')}'")


if __name__ == "__main__":
    main()
