import json
import os
import struct
import tempfile
import unittest

import numpy as np
import torch

import _paths  # noqa: F401
from safetensors_io import SafetensorsError, read_safetensors, write_safetensors


def _read_bytes(path):
    with open(path, "rb") as f:
        return f.read()


class SafetensorsRoundTrip(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()
        self.path = os.path.join(self.dir.name, "t.safetensors")

    def tearDown(self):
        self.dir.cleanup()

    def test_every_dtype_shape_and_the_metadata_survive_a_round_trip(self):
        rng = np.random.default_rng(0)
        tensors = {
            "a.f32": rng.standard_normal((3, 4)).astype(np.float32),
            "b.f64": rng.standard_normal((2, 1, 5)),
            "c.f16": rng.standard_normal(7).astype(np.float16),
            "d.i64": np.array(12, dtype=np.int64),
            "e.i32": np.arange(6, dtype=np.int32).reshape(2, 3),
            "f.i8": np.array([-3, 4], dtype=np.int8),
            "g.u8": np.array([255, 0], dtype=np.uint8),
            "h.empty": np.zeros((0, 3), dtype=np.float32),
            "i.torch": torch.arange(5, dtype=torch.float32),
        }
        meta = {"format": "neurotile-vla-1", "config": json.dumps({"name": "x"})}
        write_safetensors(self.path, tensors, meta)
        back, back_meta = read_safetensors(self.path)
        self.assertEqual(back_meta, meta)
        self.assertEqual(sorted(back), sorted(tensors))
        for k, v in tensors.items():
            v = v.numpy() if isinstance(v, torch.Tensor) else v
            self.assertEqual(back[k].dtype, v.dtype, k)
            self.assertEqual(back[k].shape, v.shape, k)
            self.assertTrue(np.array_equal(back[k], v), k)

    def test_layout_is_u64_header_length_then_space_padded_json_then_contiguous_data(self):
        write_safetensors(self.path, {"z": np.ones(3, np.float32), "a": np.zeros(2, np.float64)}, {"k": "v"})
        raw = _read_bytes(self.path)
        (n,) = struct.unpack("<Q", raw[:8])
        self.assertEqual(n % 8, 0)
        header_text = raw[8:8 + n].decode()
        self.assertLess(len(header_text) - len(header_text.rstrip(" ")), 8)  # padding: under 8 spaces
        header = json.loads(header_text)
        self.assertEqual(header["__metadata__"], {"k": "v"})
        self.assertEqual(header["a"], {"dtype": "F64", "shape": [2], "data_offsets": [0, 16]})
        self.assertEqual(header["z"], {"dtype": "F32", "shape": [3], "data_offsets": [16, 28]})
        self.assertEqual(len(raw), 8 + n + 28)

    def test_reads_bf16_by_widening_to_float32(self):
        values = np.array([1.0, -2.5, 3.140625], dtype=np.float32)
        bits = (values.view(np.uint32) >> 16).astype("<u2").tobytes()
        header = json.dumps({"x": {"dtype": "BF16", "shape": [3], "data_offsets": [0, 6]}}).encode()
        header += b" " * ((8 - len(header) % 8) % 8)
        with open(self.path, "wb") as f:
            f.write(struct.pack("<Q", len(header)) + header + bits)
        back, _ = read_safetensors(self.path)
        self.assertTrue(np.array_equal(back["x"], values))

    def test_truncated_file_is_refused_with_a_message_naming_the_tensor(self):
        write_safetensors(self.path, {"w": np.ones(4, np.float32)})
        raw = _read_bytes(self.path)
        with open(self.path, "wb") as f:
            f.write(raw[:-4])
        with self.assertRaisesRegex(SafetensorsError, "'w'"):
            read_safetensors(self.path)

    def test_trailing_bytes_after_the_last_tensor_are_refused(self):
        write_safetensors(self.path, {"w": np.ones(4, np.float32)})
        with open(self.path, "ab") as f:
            f.write(b"\0" * 4)
        with self.assertRaisesRegex(SafetensorsError, "data ends at"):
            read_safetensors(self.path)


if __name__ == "__main__":
    unittest.main()
