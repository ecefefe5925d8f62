"""Lists every state_dict key of the twin with its shape: the checkpoint contract.

  /usr/bin/python3 models/torch/list_keys.py models/tiny.json            # key <TAB> shape <TAB> dtype
  /usr/bin/python3 models/torch/list_keys.py models/tiny.json --sie-fused
  /usr/bin/python3 models/torch/list_keys.py --update-doc docs/checkpoint-keys.md

--update-doc rewrites the generated sections of the key document (between the
`<!-- generated:NAME -->` and `<!-- end generated -->` markers) from the configs in models/.
"""
import argparse
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from spike_vla import build_skeleton, load_config  # noqa: E402

MODELS_DIR = os.path.normpath(os.path.join(HERE, ".."))
BN_FIELDS = ("weight", "bias", "running_mean", "running_var")


def key_rows(config, sie_fused=False):
    """[(key, shape tuple, dtype name)] in state_dict order."""
    model = build_skeleton(config, sie_fused=sie_fused)
    return [(k, tuple(v.shape), str(v.dtype).replace("torch.", "")) for k, v in model.state_dict().items()]


def module_of(key):
    """The table a key is listed under: one SVE layer, one SIE layer, one MWSF layer, ..."""
    p = key.split(".")
    if "bert" in p:
        b = p.index("bert")
        base = ".".join(p[:b + 1])
        rest = p[b + 1:]
        if rest[0] == "encoder":
            return f"{base}.encoder.layer.{rest[2]}"
        if rest[0] == "embeddings":
            return f"{base}.embeddings"
        return base
    if p[0] == "sve":
        p = p[1:]
        return "sve." + (".".join(p[:2]) if len(p) > 1 and p[1].isdigit() else p[0])
    if len(p) > 1 and p[1].isdigit():
        return ".".join(p[:2])
    return p[0]


def _collapse_bn(rows):
    """Joins the four BatchNorm tensors of one BN into one table row."""
    out, i = [], 0
    while i < len(rows):
        k, shape, dtype = rows[i]
        prefix = k.rsplit(".", 1)[0]
        group = rows[i:i + 4]
        if (len(group) == 4 and [g[0] for g in group] == [f"{prefix}.{f}" for f in BN_FIELDS]
                and all(g[1] == shape for g in group)):
            out.append((f"{prefix}.{{weight,bias,running_mean,running_var}}", shape, dtype))
            i += 4
        else:
            out.append(rows[i])
            i += 1
    return out


def markdown_tables(rows):
    total = sum(_numel(s) for k, s, _ in rows if not k.endswith("num_batches_tracked"))
    rows = [r for r in rows if not r[0].endswith("num_batches_tracked")]
    lines = [f"{len(rows)} tensors (num_batches_tracked not counted), {total:,} values; all float32.", ""]
    groups = []
    for r in rows:
        m = module_of(r[0])
        if not groups or groups[-1][0] != m:
            groups.append((m, []))
        groups[-1][1].append(r)
    for m, rs in groups:
        lines += [f"`{m}`", "", "| key | shape |", "|---|---|"]
        lines += [f"| `{k}` | {list(s)} |" for k, s, _ in _collapse_bn(rs)]
        lines.append("")
    return "\n".join(lines)


def fused_difference(train_rows, fused_rows):
    train = {k for k, _, _ in train_rows}
    fused = {k for k, _, _ in fused_rows}
    if fused - train:
        raise RuntimeError(f"fused form has keys the training form lacks: {sorted(fused - train)}")
    return sorted(train - fused, key=_natural)


def _natural(key):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", key)]


def _numel(shape):
    n = 1
    for s in shape:
        n *= s
    return n


def generated_sections():
    cfg = {n: load_config(os.path.join(MODELS_DIR, f"{n}.json"))[0]
           for n in ("tiny", "libero", "sdt_v3_l", "smoothspike_base")}
    rows = {name: key_rows(c) for name, c in cfg.items()}
    sections = {"tiny": markdown_tables(rows["tiny"]), "libero": markdown_tables(rows["libero"])}
    for name in ("tiny", "libero"):
        missing = fused_difference(rows[name], key_rows(cfg[name], True))
        sections[f"{name}-fused"] = (
            f"The fused form of `{name}` has the same keys minus these {len(missing)}:\n\n"
            + "\n".join(f"- `{k}`" for k in missing) + "\n")
    head = [r for r in rows["sdt_v3_l"] if not r[0].endswith("num_batches_tracked")]
    sve = [r for r in rows["libero"] if r[0].startswith("sve.") and not r[0].endswith("num_batches_tracked")]
    if [r[0] for r in head[:len(sve)]] != [r[0][4:] for r in sve]:
        raise RuntimeError("sdt_v3_l keys are not the libero sve.* keys without the prefix")
    sections["sdt_v3_l"] = (
        f"`sdt_v3_l`: the {len(sve)} `sve.*` tensors of libero without the `sve.` prefix, then\n\n"
        + "| key | shape |\n|---|---|\n" + "\n".join(f"| `{k}` | {list(s)} |" for k, s, _ in head[len(sve):]) + "\n")
    ss = [r for r in rows["smoothspike_base"] if not r[0].endswith("num_batches_tracked")]
    lib_sie = [r for r in rows["libero"] if r[0].startswith("sie.")]
    if [(r[0], r[1]) for r in ss] != [(r[0][4:], r[1]) for r in lib_sie]:
        raise RuntimeError("smoothspike_base keys are not the libero sie.* keys without the prefix")
    sections["smoothspike_base"] = (
        f"`smoothspike_base`: exactly the {len(ss)} `sie.*` tensors of libero without the `sie.` prefix "
        f"(`bert.H1`, `bert.embeddings.*`, `bert.encoder.layer.{{0..11}}.*`, `bert.LayerNorm.weight`).\n")
    return sections


def update_doc(path):
    with open(path) as f:
        text = f.read()
    sections = generated_sections()
    for name, body in sections.items():
        pattern = re.compile(rf"(<!-- generated:{re.escape(name)} -->\n).*?(<!-- end generated -->)", re.S)
        if not pattern.search(text):
            raise SystemExit(f"{path}: no '<!-- generated:{name} -->' ... '<!-- end generated -->' section")
        text = pattern.sub(lambda m: m.group(1) + body.rstrip("\n") + "\n" + m.group(2), text)
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config", nargs="?")
    ap.add_argument("--sie-fused", action="store_true", help="the fused SmoothSpike inference form")
    ap.add_argument("--markdown", action="store_true", help="Markdown tables, one per module")
    ap.add_argument("--update-doc", metavar="PATH", help="rewrite the generated sections of PATH")
    args = ap.parse_args()
    if args.update_doc:
        update_doc(args.update_doc)
        return
    if not args.config:
        ap.error("give a config (models/*.json) or --update-doc PATH")
    rows = key_rows(load_config(args.config)[0], args.sie_fused)
    if args.markdown:
        print(markdown_tables(rows))
    else:
        for k, shape, dtype in rows:
            print(f"{k}\t{list(shape)}\t{dtype}")


if __name__ == "__main__":
    main()
