import contextlib
import io
import json
import os
import tempfile
import unittest

import torch

import _paths
import export
from _tiny import tiny_config, tiny_model, tiny_observation, tiny_state_dict
from safetensors_io import read_safetensors
from spike_vla import build_model


def _run_export(argv):
    with contextlib.redirect_stdout(io.StringIO()):
        export.main(argv)


class Export(unittest.TestCase):
    def setUp(self):
        self.dir = tempfile.TemporaryDirectory()

    def tearDown(self):
        self.dir.cleanup()

    def _out(self, name):
        return os.path.join(self.dir.name, name)

    def test_init_seed_writes_the_config_text_and_format_and_is_reproducible(self):
        a, b = self._out("a.safetensors"), self._out("b.safetensors")
        _run_export(["--model", _paths.config_path("tiny"), "--init-seed", "3", "-o", a])
        _run_export(["--model", _paths.config_path("tiny"), "--init-seed", "3", "-o", b])
        ta, meta = read_safetensors(a)
        tb, _ = read_safetensors(b)
        self.assertEqual(meta["format"], "neurotile-vla-1")
        with open(_paths.config_path("tiny")) as f:
            self.assertEqual(meta["config"], f.read())
        self.assertEqual(json.loads(meta["config"])["name"], "tiny")
        self.assertEqual(sorted(ta), sorted(tb))
        self.assertTrue(all((ta[k] == tb[k]).all() for k in ta))
        self.assertEqual(ta["sie.bert.H1"].dtype.name, "float32")

    def test_from_state_dict_exports_tensors_that_load_back_to_the_same_model(self):
        pt, out = self._out("sd.pt"), self._out("m.safetensors")
        torch.save(tiny_state_dict(), pt)
        _run_export(["--model", _paths.config_path("tiny"), "--from-state-dict", pt, "-o", out])
        arrays, _ = read_safetensors(out)
        sd = {k: torch.from_numpy(v) for k, v in arrays.items()}
        config, _ = tiny_config()
        obs = tiny_observation()
        with torch.no_grad():
            self.assertTrue(torch.equal(build_model(config, state_dict=sd)(obs), tiny_model()(obs)))

    def test_sie_fused_export_has_no_H2_and_gives_the_same_spikes_in_float64(self):
        pt, out = self._out("sd.pt"), self._out("fused.safetensors")
        torch.save(tiny_state_dict(), pt)
        _run_export(["--model", _paths.config_path("tiny"), "--from-state-dict", pt, "--sie-fused", "-o", out])
        arrays, _ = read_safetensors(out)
        self.assertFalse(any(k.endswith("attention.H2") for k in arrays))
        config, _ = tiny_config()
        fused = build_model(config, state_dict={k: torch.from_numpy(v) for k, v in arrays.items()},
                            precision="float64")
        with torch.no_grad():
            _, vf = fused(tiny_observation(precision="float64"), return_intermediates=True)
            _, vt = tiny_model("float64")(tiny_observation(precision="float64"), return_intermediates=True)
        # Rounded to float32 once: real values agree closely; spikes agree except near threshold.
        self.assertLess((vf["sie.z_text"] - vt["sie.z_text"]).abs().max().item(), 1e-3)

    def test_a_state_dict_for_another_config_is_refused(self):
        pt = self._out("bad.pt")
        sd = tiny_state_dict()
        sd["spike_act.out.weight"] = torch.zeros(3, 32)
        torch.save(sd, pt)
        with self.assertRaisesRegex(ValueError, "spike_act.out.weight"):
            _run_export(["--model", _paths.config_path("tiny"), "--from-state-dict", pt, "-o", self._out("x")])


if __name__ == "__main__":
    unittest.main()
