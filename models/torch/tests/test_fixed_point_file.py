import os
import re
import subprocess
import tempfile
import unittest

import torch

import _paths  # noqa: F401 (puts models/torch on sys.path)
import fixed_point_file
from safetensors_io import read_safetensors, write_safetensors

# The built CLI; ctest's torch_fixed_point_file sets it (tests/CMakeLists.txt).
NEUROTILE = os.environ.get("NEUROTILE_BINARY")
# Tensors up to this many elements are checked by digest (FNV-1a runs byte by byte in Python);
# larger ones, which the compile copies from the checkpoint, against the checkpoint.
_DIGEST_UP_TO = 1 << 16

_TORCH_DTYPES = {"I8": torch.int8, "I32": torch.int32, "I64": torch.int64, "F32": torch.float64,
                 "F64": torch.float64}


def fnv1a_of_doubles(tensor):
    """ir::content_digest: FNV-1a (64-bit) of every element as its little-endian double."""
    h = 0xcbf29ce484222325
    for byte in tensor.to(torch.float64).numpy().astype("<f8").tobytes():
        h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def printed_params(ir_text):
    """{key: (shape, dtype, digest)} of the `param` lines ir::print writes."""
    out = {}
    for m in re.finditer(r"^param (\S+) \[([^\]]*)\] (\w+) fnv1a=([0-9a-f]{16})$", ir_text, re.M):
        shape = [int(d) for d in m.group(2).split(", ")] if m.group(2) else []
        out[m.group(1)] = (shape, m.group(3), int(m.group(4), 16))
    return out


class FixedPointFileFormat(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def _file(self, metadata):
        path = os.path.join(self.dir.name, "f.safetensors")
        write_safetensors(path, {}, metadata)
        return path

    def test_a_file_of_another_format_or_version_is_refused_naming_it(self):
        with self.assertRaisesRegex(fixed_point_file.FixedPointFileError, "format is 'neurotile-vla-1'"):
            fixed_point_file.load(self._file({"format": "neurotile-vla-1", "version": "1"}))
        with self.assertRaisesRegex(fixed_point_file.FixedPointFileError, "version is '2'"):
            fixed_point_file.load(self._file({"format": "neurotile-fixed-point", "version": "2"}))

    def test_attributes_decode_from_their_typed_pairs(self):
        graph = ('{"model":"m","timesteps":1,"inputs":["x"],"outputs":["x"],'
                 '"values":[{"name":"x","shape":[2],"domain":"real","timing":"fixed","unit":1.0}],'
                 '"nodes":[{"name":"x","op":"input","module":"input","inputs":[],"outputs":["x"],'
                 '"params":{},"attrs":{"out_scale":["float",2.0],"bound":["float","inf"],'
                 '"codes":["ints",[]],"fixed_point":["bool",true]}}]}')
        g, tensors = fixed_point_file.load(self._file(
            {"format": "neurotile-fixed-point", "version": "1", "graph": graph}))
        attrs = g["nodes"][0]["attrs"]
        self.assertEqual(attrs, {"out_scale": 2.0, "bound": float("inf"), "codes": [],
                                 "fixed_point": True})
        self.assertEqual(tensors, {})
        bad = graph.replace('["ints",[]]', '["ints",[1.5]]')
        with self.assertRaisesRegex(fixed_point_file.FixedPointFileError, r"attrs.codes\[0\] is 1.5"):
            fixed_point_file.load(self._file(
                {"format": "neurotile-fixed-point", "version": "1", "graph": bad}))


@unittest.skipUnless(NEUROTILE, "needs the CLI: ctest runs this as torch_fixed_point_file")
class FixedPointFileOfTheCli(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        d = cls.dir.name
        cls.ckpt, cls.ir, cls.path = (os.path.join(d, n) for n in (
            "tiny.safetensors", "tiny.ir", "tiny-fixed.safetensors"))
        ckpt = cls.ckpt
        for argv in (["init-checkpoint", "--model", "tiny", "--seed", "3", "-o", ckpt],
                     ["compile", ckpt, "--report-count", "0", "-o", cls.ir, "--export-quant",
                      cls.path]):
            subprocess.run([NEUROTILE] + argv, check=True, capture_output=True)
        with open(cls.ir) as f:
            cls.ir_text = f.read()

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_every_param_has_the_values_and_dtype_the_compiled_graph_prints(self):
        graph, tensors = fixed_point_file.load(self.path)
        printed = printed_params(self.ir_text)
        self.assertEqual(sorted(tensors), sorted(printed))
        checkpoint, _ = read_safetensors(self.ckpt)
        for key, (shape, dtype, digest) in printed.items():
            self.assertEqual(graph["tensor_dtypes"][key], dtype, key)
            self.assertEqual(tensors[key].dtype, _TORCH_DTYPES[dtype], key)
            self.assertEqual(list(tensors[key].shape), shape, key)
            if tensors[key].numel() <= _DIGEST_UP_TO:
                self.assertEqual(fnv1a_of_doubles(tensors[key]), digest, key)
            else:
                want = torch.from_numpy(checkpoint[key].astype("float64"))
                self.assertTrue(torch.equal(tensors[key].to(torch.float64), want), key)

    def test_the_graph_has_the_compiled_graphs_nodes_and_fixed_point_attributes(self):
        graph, tensors = fixed_point_file.load(self.path)
        self.assertEqual(graph["model"], "tiny")
        self.assertEqual(len(graph["nodes"]), len(re.findall(r"^%\d+ ", self.ir_text, re.M)))
        linear = next(n for n in graph["nodes"] if n["op"] == "linear")
        self.assertIs(linear["attrs"]["fixed_point"], True)
        self.assertEqual(len(linear["attrs"]["requant_multiplier"]),
                         tensors[linear["params"]["weight"]].shape[0])
        self.assertEqual(tensors[linear["params"]["weight"]].dtype, torch.int8)
        self.assertIsInstance(linear["attrs"]["out_scale"], float)


if __name__ == "__main__":
    unittest.main()
