"""qat.py: the differentiable fixed-point forward on tiny (the export of `compile --export-quant`,
so the tests that need it run with the CLI: ctest's torch_qat_tiny sets NEUROTILE_BINARY) and
the quantize pass's arithmetic it recomputes (no CLI)."""
import functools
import json
import os
import subprocess
import tempfile
import unittest

import numpy as np
import torch

import _paths  # noqa: F401 (puts models/torch on sys.path)
import fixed_point
import fixed_point_file
import qat
from safetensors_io import read_safetensors, write_safetensors

NEUROTILE = os.environ.get("NEUROTILE_BINARY")
_TMP = tempfile.TemporaryDirectory()


def _cli(*args):
    done = subprocess.run([NEUROTILE, *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise AssertionError(f"neurotile {' '.join(args)} failed:\n{done.stderr}")
    return done


def _path(name):
    return os.path.join(_TMP.name, name)


@functools.lru_cache(maxsize=None)
def _tiny():
    """The tiny checkpoint (init-checkpoint --seed 0), its 8-bit export and, per synthetic
    observation 1 and 2, the graph inputs and the float model's actions (eval f64)."""
    _cli("init-checkpoint", "--model", "tiny", "--seed", "0", "-o", _path("tiny.safetensors"))
    _cli("compile", _path("tiny.safetensors"), "--weight-bits", "8", "--export-quant",
         _path("fixed.safetensors"))
    graph, params = fixed_point_file.load(_path("fixed.safetensors"))
    data = []
    for seed in (1, 2):
        common = ["eval", _path("tiny.safetensors"), "--synthetic", "--seed", str(seed),
                  "--precision", "f64"]
        _cli(*common, "--stage", "fixed", "--weight-bits", "8", "--dump",
             ",".join(graph["inputs"]), "-o", _path(f"in{seed}.safetensors"))
        _cli(*common, "--stage", "float", "--dump", "actions", "-o",
             _path(f"float{seed}.safetensors"))
        inputs = read_safetensors(_path(f"in{seed}.safetensors"))[0]
        target = read_safetensors(_path(f"float{seed}.safetensors"))[0]["actions"]
        data.append(({n: torch.from_numpy(np.array(inputs[n])) for n in graph["inputs"]},
                     torch.from_numpy(np.array(target))))
    return graph, params, data


def _loss(model, data):
    with torch.no_grad():
        return sum(float(((model(feed, keep=[])["actions"] - target) ** 2).mean())
                   for feed, target in data) / len(data)


@unittest.skipUnless(NEUROTILE, "needs the CLI (NEUROTILE_BINARY): ctest torch_qat_tiny")
class QatTiny(unittest.TestCase):
    def test_forward_equals_exact_twin_before_training(self):
        graph, params, data = _tiny()
        model = qat.QatModel(graph, params)
        neurons = [n["outputs"][0] for n in graph["nodes"]
                   if n["op"] in ("lif", "multispike", "wta_topk", "linear", "conv2d")]
        feed = data[0][0]
        ours = model(feed, keep=neurons)
        exact = fixed_point.run(graph, params, feed, keep=neurons)
        self.assertTrue(ours["actions"].requires_grad)
        for name in neurons + ["actions"]:
            self.assertTrue(torch.equal(ours[name].detach(), exact[name]), name)

    def test_codes_recomputed_from_unchanged_weights_equal_export(self):
        graph, params, _ = _tiny()
        model = qat.QatModel(graph, params)
        for name in model.synaptic_nodes():
            node, q = model.nodes[name], model.codes(name)
            self.assertTrue(torch.equal(q["weight"], params[node.params["weight"]].double()),
                            name)
            self.assertEqual(q["weight_scale"].tolist(), node.attr("weight_scale"), name)
            self.assertEqual(q["requant_multiplier"], node.attr("requant_multiplier"), name)
            self.assertEqual(q["requant_shift"], node.attr("requant_shift"), name)
            if "bias" in node.params:
                self.assertTrue(torch.equal(q["bias"], params[node.params["bias"]].double()),
                                name)
                self.assertEqual(q["bias_shift"], node.attr("bias_shift"), name)
        # and the export written back holds the same graph and tensors
        qat.write_export(model, _path("fixed.safetensors"), _path("same.safetensors"))
        g2, p2 = fixed_point_file.load(_path("same.safetensors"))
        self.assertEqual(g2["nodes"], graph["nodes"])
        self.assertTrue(all(torch.equal(p2[k], params[k]) and p2[k].dtype == params[k].dtype
                            for k in params))

    def test_gradients_reach_every_trainable_weight_and_are_finite(self):
        graph, params, data = _tiny()
        model = qat.QatModel(graph, params)
        feed, target = data[0]
        ((model(feed, keep=[])["actions"] - target) ** 2).mean().backward()
        for name in model.synaptic_nodes():
            key = model._keys[name]
            grad = model.weights[key].grad
            self.assertIsNotNone(grad, name)
            self.assertTrue(bool(torch.isfinite(grad).all()), name)
            self.assertGreater(float(grad.abs().sum()), 0.0, name)
            if key in model.biases:
                self.assertTrue(bool(torch.isfinite(model.biases[key].grad).all()), name)

    def test_adam_steps_reduce_distillation_loss_on_training_observations(self):
        graph, params, data = _tiny()
        model = qat.QatModel(graph, params)
        trained = [p for k, p in list(model.weights.items()) + list(model.biases.items())
                   if k in {model._keys[n] for n in model.synaptic_nodes()
                            if n.startswith("spike_act")}]
        before = _loss(model, data)
        opt = torch.optim.Adam(trained, lr=1e-3)
        for _ in range(5):
            opt.zero_grad()
            for feed, target in data:
                (((model(feed, keep=[])["actions"] - target) ** 2).mean() / len(data)).backward()
            opt.step()
        after = _loss(model, data)
        self.assertLess(after, 0.9 * before)
        # the fine-tuned forward is still the exact twin on the codes it recomputes
        tuned_graph, tuned_params = model.fixed_point_graph()
        feed = data[0][0]
        with torch.no_grad():
            self.assertTrue(torch.equal(model(feed, keep=[])["actions"],
                                        fixed_point.run(tuned_graph, tuned_params, feed,
                                                        keep=[])["actions"]))


@unittest.skipUnless(NEUROTILE, "needs the CLI (NEUROTILE_BINARY): ctest torch_qat_tiny")
class QatImport(unittest.TestCase):
    """compile --import-quant of a fine-tuned export: the binary holds exactly the trained codes
    and the simulator, its fixed-point interpreter check and the twin agree bit for bit."""

    def test_compiled_fine_tuned_export_holds_its_codes_and_simulates_as_the_twin(self):
        graph, params, data = _tiny()
        model = qat.QatModel(graph, params)
        head = [p for n in model.synaptic_nodes() if n.startswith("spike_act")
                for p in model.node_parameters(n)]
        opt = torch.optim.Adam(head, lr=1e-3)
        for _ in range(2):
            opt.zero_grad()
            feed, target = data[0]
            ((model(feed, keep=[])["actions"] - target) ** 2).mean().backward()
            opt.step()
        tuned = _path("tuned.safetensors")
        qat.write_export(model, _path("fixed.safetensors"), tuned)
        _, tuned_params = fixed_point_file.load(tuned)
        changed = sum(int((tuned_params[k] != params[k]).sum()) for k in params)
        self.assertGreater(changed, 0)
        _cli("compile", _path("tiny.safetensors"), "--weight-bits", "8", "--report-count", "0",
             "--import-quant", tuned, "-o", _path("tuned.ntb"), "--export-quant",
             _path("back.safetensors"))
        back_graph, back_params = fixed_point_file.load(_path("back.safetensors"))
        tuned_graph, _ = fixed_point_file.load(tuned)
        self.assertEqual(back_graph["nodes"], tuned_graph["nodes"])
        for key, codes in tuned_params.items():
            self.assertTrue(torch.equal(back_params[key], codes), key)
        _cli("simulate", _path("tuned.ntb"), "--synthetic", "--seed", "1", "--check", "--json",
             _path("sim.json"))
        with open(_path("sim.json")) as f:
            facts = json.load(f)
        self.assertTrue(facts["check"]["bit_exact"])
        feed = data[0][0]
        twin = fixed_point.run(*fixed_point_file.load(tuned), feed, keep=[])["actions"]
        self.assertTrue(torch.equal(torch.tensor(facts["actions"], dtype=torch.float64), twin))

    def test_unchanged_export_compiles_to_the_same_binary_bytes(self):
        graph, params, _ = _tiny()
        same = _path("unchanged.safetensors")
        qat.write_export(qat.QatModel(graph, params), _path("fixed.safetensors"), same)
        common = ["compile", _path("tiny.safetensors"), "--weight-bits", "8", "--report-count",
                  "0"]
        _cli(*common, "-o", _path("plain.ntb"))
        _cli(*common, "--import-quant", same, "-o", _path("imported.ntb"))
        with open(_path("plain.ntb"), "rb") as a, open(_path("imported.ntb"), "rb") as b:
            self.assertEqual(a.read(), b.read())

    def test_export_with_another_threshold_is_refused_and_writes_nothing(self):
        _tiny()
        arrays, metadata = read_safetensors(_path("fixed.safetensors"))
        graph = json.loads(metadata["graph"])
        lif = next(n for n in graph["nodes"] if n["op"] == "lif")
        lif["attrs"]["threshold_code"][1] += 1
        metadata = dict(metadata, graph=json.dumps(graph))
        bad = _path("bad.safetensors")
        write_safetensors(bad, arrays, metadata)
        out = _path("bad.ntb")
        done = subprocess.run([NEUROTILE, "compile", _path("tiny.safetensors"), "--report-count",
                               "0", "--import-quant", bad, "-o", out],
                              capture_output=True, text=True)
        self.assertNotEqual(done.returncode, 0)
        self.assertIn(f"'{lif['name']}'", done.stderr)
        self.assertIn("threshold_code", done.stderr)
        self.assertFalse(os.path.exists(out))


class QuantizeArithmetic(unittest.TestCase):
    def test_weight_codes_scale_by_channel_max_and_round_half_to_even(self):
        w = torch.tensor([[1.27, -0.005, 0.015, 0.025], [0.0, 0.0, 0.0, 0.0]],
                         dtype=torch.float64)
        codes, scale = qat.weight_codes(w, 8)
        self.assertEqual(scale.tolist(), [1.27 / 127, 1.0])
        self.assertEqual(codes[1].tolist(), [0, 0, 0, 0])
        self.assertEqual(codes[0, 0].item(), 127)
        expect = [float(torch.round(torch.tensor(v, dtype=torch.float64) / (1.27 / 127)))
                  for v in (-0.005, 0.015, 0.025)]
        self.assertEqual(codes[0, 1:].tolist(), expect)
        ties = torch.tensor([[127.0, 0.5, 1.5, 2.5, -0.5]], dtype=torch.float64)
        self.assertEqual(qat.weight_codes(ties, 8)[0][0, 1:].tolist(), [0.0, 2.0, 2.0, -0.0])

    def test_requant_factor_normalises_the_multiplier_to_31_bits(self):
        self.assertEqual(qat.requant_factor(0.5), (1 << 30, 31))
        m, s = qat.requant_factor(3.0e-3)
        self.assertTrue((1 << 30) <= m < (1 << 31))
        self.assertEqual(m, round(3.0e-3 * 2 ** s))
        self.assertEqual(qat.requant_factor(0.0), (0, 0))
        with self.assertRaises(ValueError):
            qat.requant_factor(2.0 ** 40)  # the shift clamps at 0: more than 31 bits


if __name__ == "__main__":
    unittest.main()
