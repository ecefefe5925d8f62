"""Folds SmoothSpike's transforms into the adjacent weights: training form -> fused inference form.

H1 = msign(bert.H1), H2 = msign(attention.H2), H3[j] = msign(H3)[j], each evaluated in float32
exactly as the forward does; the products run in float64 and are rounded once to `out_dtype`
(float32 for checkpoints). `bert.H1` stays: the embedding's `. H1` and the output's `. H1^T`
cannot be folded. Formulas (W [out, in], b a column): docs/checkpoint-keys.md, "Fused inference form".

  /usr/bin/python3 models/torch/fuse.py train.safetensors -o fused.safetensors
"""
import argparse
import json
import os
import re
import sys

import torch

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from neurons import msign  # noqa: E402
from safetensors_io import read_safetensors, write_safetensors  # noqa: E402


def _sign64(t):
    return msign(torch.as_tensor(t)).to(torch.float64)


def fuse_sie_state_dict(state_dict, prefix, out_dtype=torch.float32):
    """A new state_dict with every `{prefix}encoder.layer.{i}` of the SmoothSpike at `prefix`
    (e.g. 'sie.bert.' or 'bert.') folded; other keys are copied unchanged."""
    sd = {k: torch.as_tensor(v) for k, v in state_dict.items()}
    h1_key = f"{prefix}H1"
    if h1_key not in sd:
        raise ValueError(f"no '{h1_key}' in the state_dict: nothing to fuse at prefix '{prefix}'")
    layer_re = re.compile(rf"^{re.escape(prefix)}encoder\.layer\.(\d+)\.attention\.H2$")
    layers = sorted(int(m.group(1)) for m in (layer_re.match(k) for k in sd) if m)
    if not layers:
        raise ValueError(f"no '{prefix}encoder.layer.*.attention.H2': the state_dict is already fused")
    h1 = _sign64(sd[h1_key])
    out = dict(sd)

    def w64(key):
        return sd[key].to(torch.float64)

    def put(key, value):
        out[key] = value.to(out_dtype)

    for i in layers:
        p = f"{prefix}encoder.layer.{i}."
        h2 = _sign64(sd[p + "attention.H2"])
        h3 = _sign64(sd[p + "H3"])
        blocks, n = h3.shape[0], h3.shape[-1]
        a = p + "attention.self."
        put(a + "query.weight", w64(a + "query.weight") @ h1)
        put(a + "key.weight", w64(a + "key.weight") @ h1)
        put(a + "value.weight", h2.t() @ w64(a + "value.weight") @ h1)
        put(a + "value.bias", h2.t() @ w64(a + "value.bias"))
        o = p + "attention.output.dense."
        put(o + "weight", h1.t() @ w64(o + "weight") @ h2)
        put(o + "bias", h1.t() @ w64(o + "bias"))
        up = p + "intermediate.dense."
        wi, bi = w64(up + "weight"), w64(up + "bias")
        put(up + "weight", torch.cat([h3[j].t() @ wi[j * n:(j + 1) * n] @ h1 for j in range(blocks)], 0))
        put(up + "bias", torch.cat([h3[j].t() @ bi[j * n:(j + 1) * n] for j in range(blocks)], 0))
        dn = p + "output.dense."
        wd = w64(dn + "weight")
        put(dn + "weight", torch.cat([h1.t() @ wd[:, j * n:(j + 1) * n] @ h3[j] for j in range(blocks)], 1))
        put(dn + "bias", h1.t() @ w64(dn + "bias"))
        del out[p + "attention.H2"]
        del out[p + "H3"]
    return out


def sie_prefix_of(state_dict):
    if any(k.startswith("sie.bert.") for k in state_dict):
        return "sie.bert."
    if any(k.startswith("bert.") for k in state_dict):
        return "bert."
    raise ValueError("the state_dict has no SmoothSpike keys ('sie.bert.*' or 'bert.*')")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("input", help="training-form checkpoint (.safetensors)")
    ap.add_argument("-o", "--output", required=True)
    ap.add_argument("--float64", action="store_true", help="keep the folded weights in float64 (for tests)")
    args = ap.parse_args()
    arrays, metadata = read_safetensors(args.input)
    sd = {k: torch.from_numpy(v) for k, v in arrays.items()}
    fused = fuse_sie_state_dict(sd, sie_prefix_of(sd), torch.float64 if args.float64 else torch.float32)
    if "config" in metadata:
        json.loads(metadata["config"])  # refuse to pass on a broken config
    write_safetensors(args.output, fused, metadata)
    print(f"wrote {args.output}: {len(fused)} tensors, SmoothSpike fused")


if __name__ == "__main__":
    main()
