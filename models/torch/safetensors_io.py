"""A small safetensors reader and writer (numpy, json, struct only).

Layout: u64 little-endian header length L, then L bytes of JSON
  {"<name>": {"dtype": "F32", "shape": [..], "data_offsets": [begin, end]}, ..., "__metadata__": {str: str}}
padded with spaces to a multiple of 8, then the tensor bytes (little-endian, C order), the
offsets relative to the end of the header, contiguous and ending at the end of the file.
"""
import json
import os
import struct

import numpy as np

# safetensors dtype name -> numpy dtype (little-endian). BF16 has no numpy type: it is read as
# raw uint16 and widened to float32.
_DTYPES = {
    "F64": np.dtype("<f8"), "F32": np.dtype("<f4"), "F16": np.dtype("<f2"),
    "I64": np.dtype("<i8"), "I32": np.dtype("<i4"), "I16": np.dtype("<i2"), "I8": np.dtype("i1"),
    "U8": np.dtype("u1"), "BOOL": np.dtype("?"),
}
_NAMES = {v: k for k, v in _DTYPES.items()}
_MAX_HEADER_BYTES = 100 * 1024 * 1024


class SafetensorsError(ValueError):
    pass


def _to_numpy(value):
    if isinstance(value, np.ndarray):
        return value
    try:
        import torch
        if isinstance(value, torch.Tensor):
            return value.detach().cpu().contiguous().numpy()
    except ImportError:
        pass
    return np.asarray(value)


def write_safetensors(path, tensors, metadata=None):
    """Writes {name: array or torch tensor} to `path` (keys sorted), via a temporary file renamed
    into place. `metadata` is a {str: str} dict stored as "__metadata__"."""
    header, blobs, offset = {}, [], 0
    for name in sorted(tensors):
        if name == "__metadata__":
            raise SafetensorsError("'__metadata__' is reserved and cannot name a tensor")
        arr = _to_numpy(tensors[name])
        if not arr.flags.c_contiguous:
            arr = arr.copy(order="C")  # np.ascontiguousarray would turn a 0-d array into 1-d
        dt = arr.dtype.newbyteorder("<") if arr.dtype.byteorder == ">" else arr.dtype
        if dt not in _NAMES:
            raise SafetensorsError(f"tensor '{name}': dtype {arr.dtype} cannot be stored "
                                   f"(supported: {sorted(_NAMES.values())})")
        data = arr.astype(dt, copy=False).tobytes()
        header[name] = {"dtype": _NAMES[dt], "shape": list(arr.shape), "data_offsets": [offset, offset + len(data)]}
        blobs.append(data)
        offset += len(data)
    if metadata:
        for k, v in metadata.items():
            if not isinstance(k, str) or not isinstance(v, str):
                raise SafetensorsError(f"metadata entry {k!r}: keys and values must be strings")
        header["__metadata__"] = dict(metadata)
    text = json.dumps(header, separators=(",", ":")).encode("utf-8")
    text += b" " * ((8 - len(text) % 8) % 8)
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "wb") as f:
        f.write(struct.pack("<Q", len(text)))
        f.write(text)
        for b in blobs:
            f.write(b)
    os.replace(tmp, path)


def read_safetensors(path):
    """Returns ({name: numpy array}, {metadata}); validates header, dtypes, offsets and size."""
    with open(path, "rb") as f:
        raw = f.read()
    if len(raw) < 8:
        raise SafetensorsError(f"{path}: {len(raw)} bytes, too short for the 8-byte header length")
    (n,) = struct.unpack("<Q", raw[:8])
    if n > _MAX_HEADER_BYTES or 8 + n > len(raw):
        raise SafetensorsError(f"{path}: header length {n} exceeds the file ({len(raw)} bytes) or the "
                               f"{_MAX_HEADER_BYTES}-byte limit")
    try:
        header = json.loads(raw[8:8 + n].decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as e:
        raise SafetensorsError(f"{path}: header is not valid JSON ({e})") from None
    if not isinstance(header, dict):
        raise SafetensorsError(f"{path}: header must be a JSON object")
    metadata = header.pop("__metadata__", {}) or {}
    data = memoryview(raw)[8 + n:]
    entries = sorted(header.items(), key=lambda kv: kv[1].get("data_offsets", [0])[0])
    tensors, expected_begin = {}, 0
    for name, info in entries:
        dtype, shape, offs = info.get("dtype"), info.get("shape"), info.get("data_offsets")
        if dtype not in _DTYPES and dtype != "BF16":
            raise SafetensorsError(f"{path}: tensor '{name}' has dtype {dtype!r}; supported "
                                   f"{sorted(list(_DTYPES) + ['BF16'])}")
        if not isinstance(shape, list) or not all(isinstance(s, int) and s >= 0 for s in shape):
            raise SafetensorsError(f"{path}: tensor '{name}' has shape {shape!r}, expected a list of sizes")
        if not (isinstance(offs, list) and len(offs) == 2 and offs[0] == expected_begin and offs[1] >= offs[0]):
            raise SafetensorsError(f"{path}: tensor '{name}' data_offsets {offs!r} are not contiguous "
                                   f"(expected to begin at {expected_begin})")
        itemsize = 2 if dtype == "BF16" else _DTYPES[dtype].itemsize
        count = int(np.prod(shape)) if shape else 1
        if offs[1] - offs[0] != count * itemsize:
            raise SafetensorsError(f"{path}: tensor '{name}' holds {offs[1] - offs[0]} bytes, shape {shape} "
                                   f"x {dtype} needs {count * itemsize}")
        if offs[1] > len(data):
            raise SafetensorsError(f"{path}: tensor '{name}' ends at {offs[1]}, past the data ({len(data)} bytes)")
        chunk = data[offs[0]:offs[1]]
        if dtype == "BF16":
            bits = np.frombuffer(chunk, dtype="<u2").astype(np.uint32) << 16
            arr = bits.view(np.float32)
        else:
            arr = np.frombuffer(chunk, dtype=_DTYPES[dtype]).copy()
        tensors[name] = arr.reshape(tuple(shape))
        expected_begin = offs[1]
    if expected_begin != len(data):
        raise SafetensorsError(f"{path}: tensor data ends at {expected_begin}, the file has {len(data)} data bytes")
    return tensors, metadata
