"""Writes the PyTorch checkpoints the .pt reader's tests read (tests/compiler/frontend/pt/).

  /usr/bin/python3 write_pt_files.py OUT_DIR
      every file of the suite into OUT_DIR (well-formed ones with torch.save, hostile ones by
      hand); the hostile payloads would create OUT_DIR/ran_* if anything ran them.
  /usr/bin/python3 write_pt_files.py --seeds OUT_DIR
      only the well-formed files, small: the fuzz seeds of fuzz/pt_fuzz.cpp.
  /usr/bin/python3 write_pt_files.py --convert IN.safetensors OUT.pt [--layout LAYOUT]
      the tensors of IN as a torch.save checkpoint laid out as LAYOUT (see LAYOUTS; default
      lightning: {"state_dict": ..., "epoch", "optimizer_states"}).
  /usr/bin/python3 write_pt_files.py --convert-layouts IN.safetensors OUT_DIR
      the tensors of IN in every layout of LAYOUTS, each under its file name in OUT_DIR.

Exits 77 when torch cannot be imported (the tests then skip, naming python3-torch).
"""
import argparse
import collections
import io
import os
import pickle
import sys
import zipfile

try:
    import torch
except ImportError:
    print("python3-torch is not installed", file=sys.stderr)
    sys.exit(77)

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "..", "..", "models", "torch"))


def values(dtype):
    """[[-1, -0.5, 0], [0.5, 1, 1.5]] for floats, [[-2, -1, 0], [1, 2, 3]] for signed ints,
    [[0, 1, 2], [3, 4, 5]] for unsigned: exact in every dtype."""
    if dtype.is_floating_point:
        return (torch.arange(6, dtype=torch.float64) * 0.5 - 1).reshape(2, 3).to(dtype)
    if dtype in (torch.uint8, torch.bool):
        return torch.arange(6).reshape(2, 3).to(dtype)
    return (torch.arange(6) - 2).reshape(2, 3).to(dtype)


def dtypes_checkpoint():
    sd = collections.OrderedDict()
    for name, dtype in [("f32", torch.float32), ("f64", torch.float64), ("f16", torch.float16),
                        ("bf16", torch.bfloat16), ("u8", torch.uint8), ("i8", torch.int8),
                        ("i32", torch.int32), ("i64", torch.int64), ("bool", torch.bool),
                        ("i16", torch.int16)]:
        sd[name] = values(dtype)
    sd["complex64"] = torch.zeros(2, dtype=torch.complex64)
    sd["parameter"] = torch.nn.Parameter(values(torch.float32))
    sd["scalar"] = torch.tensor(2.5)
    sd["empty"] = torch.zeros(0, 3)
    return sd


def views_checkpoint():
    base = torch.arange(12, dtype=torch.float32).reshape(3, 4)
    return {"base": base, "row": base[1], "transposed": base.t(), "column": base[:, 2],
            "expanded": torch.tensor([7.0]).expand(3)}


def lightning_checkpoint():
    torch.manual_seed(0)
    net = torch.nn.Sequential(torch.nn.Linear(3, 2), torch.nn.BatchNorm1d(2))
    opt = torch.optim.Adam(net.parameters(), lr=0.01)
    net(torch.randn(4, 3)).sum().backward()
    opt.step()
    sched = torch.optim.lr_scheduler.StepLR(opt, step_size=10)
    return {"epoch": 3, "global_step": 120, "pytorch-lightning_version": "1.9.0",
            "state_dict": net.state_dict(), "optimizer_states": [opt.state_dict()],
            "lr_schedulers": [sched.state_dict()],
            "hyper_parameters": {"lr": 0.01, "name": "tiny", "betas": (0.9, 0.999)}}


def write_archive(path, pickle_bytes, storages, folder="archive", byteorder=b"little"):
    """A torch.save-shaped zip written by hand: data.pkl, data/<key>, byteorder, version."""
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        z.writestr(f"{folder}/data.pkl", pickle_bytes)
        for key, data in storages.items():
            z.writestr(f"{folder}/data/{key}", data)
        if byteorder is not None:
            z.writestr(f"{folder}/byteorder", byteorder)
        z.writestr(f"{folder}/version", b"3\n")


class AttributeDict(dict):
    """As Lightning's hyper-parameters: a dict subclass, pickled as NEWOBJ then SETITEMS."""


class FakeStorage:
    def __init__(self, key, type_, numel):
        self.key, self.type, self.numel = key, type_, numel


class FakeTensor:
    """Pickles as torch does (_rebuild_tensor_v2 of a persistent storage id), with any view."""

    def __init__(self, storage, offset, size, stride):
        self.args = (storage, offset, tuple(size), tuple(stride), False, collections.OrderedDict())

    def __reduce__(self):
        return (torch._utils._rebuild_tensor_v2, self.args)


class StoragePickler(pickle.Pickler):
    def persistent_id(self, obj):
        if isinstance(obj, FakeStorage):
            return ("storage", obj.type, obj.key, "cpu", obj.numel)
        return None


def pickled(obj, protocol=2):
    buf = io.BytesIO()
    StoragePickler(buf, protocol=protocol).dump(obj)
    return buf.getvalue()


def floats(n):
    return torch.arange(n, dtype=torch.float32).numpy().tobytes()


def rewrite_entry(path, suffix, change):
    """Rewrites the entry of `path` whose name ends in `suffix` with change(bytes)."""
    with zipfile.ZipFile(path) as z:
        entries = [(info, z.read(info.filename)) for info in z.infolist()]
    with zipfile.ZipFile(path, "w", zipfile.ZIP_STORED) as z:
        for info, data in entries:
            z.writestr(info.filename, change(data) if info.filename.endswith(suffix) else data)


class RunsCommand:
    def __init__(self, fn, arg):
        self.fn, self.arg = fn, arg

    def __reduce__(self):
        return (self.fn, (self.arg,))


def write_hostile(out):
    weights = {"w": torch.ones(2)}
    marker = os.path.join(out, "ran_os_system")
    # GLOBAL 'os system': os.system pickles as posix.system, so the module is renamed in the bytes.
    path = os.path.join(out, "global_os_system.pt")
    torch.save({"state_dict": weights, "hook": RunsCommand(os.system, "touch " + marker)}, path,
               pickle_protocol=2)
    rewrite_entry(path, "data.pkl", lambda b: b.replace(b"cposix\nsystem\n", b"cos\nsystem\n"))
    eval_marker = os.path.join(out, "ran_eval")
    torch.save({"state_dict": weights,
                "hook": RunsCommand(eval, f"open({eval_marker!r}, 'w')")},
               os.path.join(out, "builtins_eval.pt"), pickle_protocol=3)
    stack_marker = os.path.join(out, "ran_stack_global")
    torch.save({"state_dict": weights, "hook": RunsCommand(os.system, "touch " + stack_marker)},
               os.path.join(out, "posix_system_stack_global.pt"), pickle_protocol=4)
    # LONG_BINPUT 0xffffffff right after the first dict.
    write_archive(os.path.join(out, "huge_memo.pt"), b"\x80\x02}r\xff\xff\xff\xff.", {})
    # 200000 lists opened one inside the other: the stack bound.
    write_archive(os.path.join(out, "deep_stack.pt"), b"\x80\x02" + b"]" * 200000 + b".", {})
    # {"w": l} where l contains itself: a cycle, caught by the nesting bound.
    write_archive(os.path.join(out, "self_containing_list.pt"),
                  b"\x80\x02}X\x01\x00\x00\x00w]q\x00h\x00as.", {})
    # The first half of a well-formed file: no central directory.
    good = os.path.join(out, "protocol2.pt")
    with open(good, "rb") as f:
        data = f.read()
    with open(os.path.join(out, "truncated.pt"), "wb") as f:
        f.write(data[:len(data) // 2])
    # 64 MiB of zeros deflated to about 64 KiB.
    with zipfile.ZipFile(os.path.join(out, "zip_bomb.pt"), "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("bomb/data.pkl", b"\0" * (64 << 20))
    float_type = torch.FloatStorage
    write_archive(os.path.join(out, "short_storage.pt"),
                  pickled({"w": FakeTensor(FakeStorage("0", float_type, 6), 0, [6], [1])}),
                  {"0": floats(6)[:12]})
    write_archive(os.path.join(out, "view_outside_storage.pt"),
                  pickled({"w": FakeTensor(FakeStorage("0", float_type, 4), 2, [3], [1])}),
                  {"0": floats(4)})
    write_archive(os.path.join(out, "big_endian.pt"),
                  pickled({"w": FakeTensor(FakeStorage("0", float_type, 2), 0, [2], [1])}),
                  {"0": floats(2)}, byteorder=b"big")


def write_all(out):
    complete = os.path.join(out, "complete")
    for stale in ["complete", "ran_os_system", "ran_eval", "ran_stack_global"]:
        if os.path.exists(os.path.join(out, stale)):
            os.remove(os.path.join(out, stale))
    write_well_formed(out)
    write_hostile(out)
    with open(complete, "w") as f:  # written last: the folder is whole
        f.write("write_pt_files.py\n")


def write_well_formed(out):
    os.makedirs(out, exist_ok=True)
    torch.save(dtypes_checkpoint(), os.path.join(out, "dtypes.pt"))
    torch.save(views_checkpoint(), os.path.join(out, "views.pt"))
    torch.save({"encoder": {"layer": {"weight": values(torch.float32)}, "bias": torch.ones(3)},
                "head.weight": torch.zeros(1, 2)}, os.path.join(out, "nested.pth"))
    torch.save(lightning_checkpoint(), os.path.join(out, "lightning.ckpt"))
    torch.save({"model": {"module.encoder.weight": values(torch.float32),
                          "module.encoder.bias": torch.ones(3)}, "epoch": 1},
               os.path.join(out, "ddp.pt"))
    torch.save({"state_dict": {"w": torch.ones(2)}, "model_ema": {"w": torch.zeros(2)},
                "config": {"lr": 0.1}}, os.path.join(out, "two_dicts.pt"))
    torch.save({"weights": {"a": {"w": torch.ones(1)}}, "step": 1},
               os.path.join(out, "unnamed_weights.pt"))
    torch.save({"state_dict": {"w": torch.ones(2)}, "args": argparse.Namespace(lr=0.1, depth=2),
                "hyper_parameters": AttributeDict(lr=0.1, warmup=torch.zeros(1))},
               os.path.join(out, "namespace.pt"))
    for protocol in (2, 3, 4, 5):
        torch.save(views_checkpoint(), os.path.join(out, f"protocol{protocol}.pt"),
                   pickle_protocol=protocol)
    torch.save(views_checkpoint(), os.path.join(out, "legacy.pt"),
               _use_new_zipfile_serialization=False)
    # The same archive re-zipped with DEFLATE (as a zip tool would): torch.save itself stores.
    with zipfile.ZipFile(os.path.join(out, "views.pt")) as z:
        entries = [(info.filename, z.read(info.filename)) for info in z.infolist()]
    with zipfile.ZipFile(os.path.join(out, "deflated.pt"), "w", zipfile.ZIP_DEFLATED) as z:
        for name, data in entries:
            z.writestr(name, data)


def prefixed(prefix, state_dict):
    return collections.OrderedDict((prefix + k, v) for k, v in state_dict.items())


def training_checkpoint(state_dict):
    """As the SDT-V3 training script saves: the weights beside the optimizer, the epoch and the
    script's argparse.Namespace."""
    first = next(iter(state_dict.values()))
    return {"model": state_dict,
            "optimizer": {"state": {0: {"exp_avg": torch.zeros_like(first)}},
                          "param_groups": [{"lr": 1e-3, "params": [0]}]},
            "epoch": 7, "args": argparse.Namespace(model="sdt_v3", lr=1e-3, epochs=200)}


# How --convert lays the tensors out (what each kind of training code saves), and the file name
# --convert-layouts gives each.
LAYOUTS = {
    "lightning": ("lightning.ckpt",
                  lambda sd: {"state_dict": sd, "epoch": 1, "optimizer_states": []}),
    # Lightning with the network as the LightningModule's attribute `model`.
    "lightning-model-prefix": ("model_prefix.ckpt",
                               lambda sd: {"state_dict": prefixed("model.", sd), "epoch": 1,
                                           "global_step": 10, "optimizer_states": []}),
    # torch.save(ddp_model.state_dict()): every key under DistributedDataParallel's `module.`.
    "ddp": ("ddp.pt", lambda sd: prefixed("module.", sd)),
    # The weights two dicts down, under a name detection does not look for.
    "nested": ("nested.pt",
               lambda sd: {"run": {"weights": sd, "step": 3}, "teacher": {"w": torch.ones(2)}}),
    "training": ("training.pt", training_checkpoint),
    # The plain state dict with one tensor the model does not use.
    "extra-key": ("extra_key.pt", lambda sd: {**sd, "ema.decay": torch.tensor([0.999])}),
}


def state_dict_of(source):
    from safetensors_io import read_safetensors
    arrays, _ = read_safetensors(source)
    return collections.OrderedDict((k, torch.from_numpy(v.copy())) for k, v in arrays.items())


def convert(source, target, layout):
    torch.save(LAYOUTS[layout][1](state_dict_of(source)), target)


def convert_layouts(source, out):
    os.makedirs(out, exist_ok=True)
    state_dict = state_dict_of(source)
    for name, lay_out in LAYOUTS.values():
        torch.save(lay_out(state_dict), os.path.join(out, name))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?")
    ap.add_argument("--convert", nargs=2, metavar=("IN", "OUT"))
    ap.add_argument("--layout", choices=sorted(LAYOUTS), default="lightning")
    ap.add_argument("--convert-layouts", nargs=2, metavar=("IN", "OUT_DIR"))
    ap.add_argument("--seeds", metavar="OUT_DIR")
    args = ap.parse_args()
    if args.seeds:
        write_well_formed(args.seeds)
    elif args.convert:
        convert(*args.convert, args.layout)
    elif args.convert_layouts:
        convert_layouts(*args.convert_layouts)
    elif args.out:
        write_all(args.out)
    else:
        ap.error("give OUT_DIR, --seeds OUT_DIR, --convert IN OUT or --convert-layouts IN OUT_DIR")


if __name__ == "__main__":
    main()
