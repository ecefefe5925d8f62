"""The fixed-point export file that `neurotile compile --export-quant FILE.safetensors` writes
(docs/fixed-point-export.md): the chip's whole fixed-point graph for a PyTorch twin.

    graph, tensors = load("tiny-fixed.safetensors")

`graph` is the "graph" metadata JSON as a dict (model, timesteps, inputs, outputs, values,
nodes) with every attribute decoded from its [type, value] pair to a plain value ("inf", "-inf"
and "nan" to floats), every value's "unit" a float, and one key added: "tensor_dtypes", the
file's dtype of every tensor ("I8", "I32", "I64", "F32", "F64"). `tensors` maps each key a node's
"params" names to a torch tensor: integer codes in their own dtype (torch.int8, torch.int32,
torch.int64), floats as torch.float64 (exact for every stored float).
"""
import json
import math
import struct

import torch

from safetensors_io import read_safetensors

FORMAT = "neurotile-fixed-point"
VERSION = "1"

_ATTR_TYPES = ("bool", "int", "float", "string", "ints", "floats")
_INT_DTYPES = {"I8": torch.int8, "I32": torch.int32, "I64": torch.int64, "U8": torch.uint8}


class FixedPointFileError(ValueError):
    pass


def _float(path, where, v):
    if isinstance(v, bool) or not isinstance(v, (int, float, str)):
        raise FixedPointFileError(f"{path}: {where} is {v!r}, expected a number")
    if isinstance(v, str):
        if v not in ("inf", "-inf", "nan"):
            raise FixedPointFileError(f"{path}: {where} is {v!r}, expected a number or "
                                      f"'inf', '-inf', 'nan'")
        return math.inf if v == "inf" else -math.inf if v == "-inf" else math.nan
    return float(v)


def _int(path, where, v):
    if isinstance(v, bool) or not isinstance(v, int):
        raise FixedPointFileError(f"{path}: {where} is {v!r}, expected an integer")
    return v


def _attr(path, where, pair):
    if not (isinstance(pair, list) and len(pair) == 2 and pair[0] in _ATTR_TYPES):
        raise FixedPointFileError(f"{path}: {where} is {pair!r}, expected [type, value] with type "
                                  f"one of {', '.join(_ATTR_TYPES)}")
    kind, v = pair
    if kind == "bool":
        if not isinstance(v, bool):
            raise FixedPointFileError(f"{path}: {where} is {v!r}, expected true or false")
        return v
    if kind == "int":
        return _int(path, where, v)
    if kind == "float":
        return _float(path, where, v)
    if kind == "string":
        if not isinstance(v, str):
            raise FixedPointFileError(f"{path}: {where} is {v!r}, expected a string")
        return v
    if not isinstance(v, list):
        raise FixedPointFileError(f"{path}: {where} is {v!r}, expected a list")
    item = _int if kind == "ints" else _float
    return [item(path, f"{where}[{i}]", x) for i, x in enumerate(v)]


def _tensor(array, dtype):
    if dtype in _INT_DTYPES:
        return torch.from_numpy(array).to(_INT_DTYPES[dtype])
    return torch.from_numpy(array.astype("float64"))


def load(path):
    """Returns (graph, tensors) of a fixed-point export file; raises FixedPointFileError naming
    the file and the entry for a file of another format or version, or a graph whose attributes,
    value names or parameter keys do not resolve."""
    arrays, metadata = read_safetensors(path)
    if metadata.get("format") != FORMAT:
        raise FixedPointFileError(f"{path}: metadata format is {metadata.get('format')!r}, not "
                                  f"{FORMAT!r}: not a fixed-point export (compile --export-quant)")
    if metadata.get("version") != VERSION:
        raise FixedPointFileError(f"{path}: metadata version is {metadata.get('version')!r}; this "
                                  f"reader reads version {VERSION}")
    try:
        graph = json.loads(metadata["graph"])
    except (KeyError, json.JSONDecodeError) as e:
        raise FixedPointFileError(f"{path}: metadata 'graph' is missing or not JSON ({e})") from None
    names = set()
    for i, v in enumerate(graph["values"]):
        v["unit"] = _float(path, f"values[{i}].unit", v["unit"])
        names.add(v["name"])
    named = set()
    for i, node in enumerate(graph["nodes"]):
        where = f"nodes[{i}] ({node['name']!r})"
        node["attrs"] = {k: _attr(path, f"{where}.attrs.{k}", p) for k, p in node["attrs"].items()}
        for name in node["inputs"] + node["outputs"]:
            if name not in names:
                raise FixedPointFileError(f"{path}: {where} names the value {name!r}, which "
                                          f"'values' does not list")
        for role, key in node["params"].items():
            if key not in arrays:
                raise FixedPointFileError(f"{path}: {where} parameter {role}: the tensor {key!r} "
                                          f"is not in the file")
            named.add(key)
    for key in arrays:
        if key not in named:
            raise FixedPointFileError(f"{path}: tensor {key!r} is named by no node")
    dtypes = _file_dtypes(path)
    graph["tensor_dtypes"] = dtypes
    return graph, {key: _tensor(array, dtypes[key]) for key, array in arrays.items()}


def _file_dtypes(path):
    """{key: safetensors dtype} from the file's header (read_safetensors, which has checked it,
    gives numpy arrays, and BF16 as float32)."""
    with open(path, "rb") as f:
        (n,) = struct.unpack("<Q", f.read(8))
        header = json.loads(f.read(n).decode("utf-8"))
    return {k: v["dtype"] for k, v in header.items() if k != "__metadata__"}
