import unittest

import torch

import _paths  # noqa: F401  (puts models/torch on sys.path)
import fixed_point
from test_fixed_point_arith import reference_requantize

T = 4


def value(name, shape, domain="real", timing="timed"):
    return {"name": name, "shape": shape, "domain": domain, "timing": timing, "unit": 1.0}


def graph_of(values, nodes, outputs):
    return {"model": "test", "timesteps": T, "inputs": ["x"], "outputs": outputs,
            "values": values, "nodes": nodes}


def input_node(shape, timing="timed"):
    return {"name": "x", "op": "input", "module": "input", "inputs": [], "outputs": ["x"],
            "params": {}, "attrs": {"out_scale": 1.0}}


class LifChargesFiresAndResetsInIntegers(unittest.TestCase):
    def run_lif(self, codes, **attrs):
        a = {"fixed_point": True, "membrane_bits": 24, "input_scale": 0.5, "tau": 2.0,
             "threshold_code": 4, "reset_code": 0, "decay_input": True}
        a.update(attrs)
        a = {k: v for k, v in a.items() if v is not None}
        g = graph_of([value("x", [1]), value("s", [1], "spike")],
                     [input_node([1]), {"name": "s", "op": "lif", "module": "m", "inputs": ["x"],
                                        "outputs": ["s"], "params": {}, "attrs": a}], ["s"])
        x = torch.tensor(codes, dtype=torch.float64).reshape(T, 1) * 0.5
        return fixed_point.run(g, {}, {"x": x})["s"].reshape(-1).tolist()

    def test_tau_two_halves_with_a_floor_shift_and_fires_at_the_threshold(self):
        # V: 0 + 5 >> 1 = 2; 2 + 3 >> 1 = 3; 3 + 2 >> 1 = 4 fires, reset 0; 0 + 5 >> 1 = 2.
        self.assertEqual(self.run_lif([5, 5, 5, 5]), [0.0, 0.0, 1.0, 0.0])

    def test_negative_charges_round_toward_minus_infinity(self):
        # floor: V = -3 >> 1 = -2; -2 + 11 >> 1 = 3; 3 + -3 >> 1 = 1; 1 + 6 >> 1 = 4 fires.
        # (Rounding toward zero would give -1, then 4: a spike at step 1 instead.)
        self.assertEqual(self.run_lif([-3, 9, 0, 7]), [0.0, 0.0, 0.0, 1.0])

    def test_a_soft_reset_subtracts_the_threshold(self):
        # decay_input false, tau 2, no reset_code: V = V - V >> 1 + c: 8 fires -> 4;
        # 4 - 2 + 8 = 10 fires -> 6; 6 - 3 + 2 = 5 fires (a hard reset to 0 would give 2).
        s = self.run_lif([8, 8, 2, 0], decay_input=False, reset_code=None)
        self.assertEqual(s, [1.0, 1.0, 1.0, 0.0])


class LinearRequantizesAsTheDefinition(unittest.TestCase):
    def test_codes_weights_bias_and_shifts_give_the_reference_integers(self):
        w = torch.tensor([[3, -7, 127], [-128, 5, 0]], dtype=torch.int8)
        bias = torch.tensor([1234567, -89], dtype=torch.int64)
        mult, shift, f, out_scale = [1500000000, 987654321], 20, 12, 2.0 ** -10
        attrs = {"fixed_point": True, "membrane_bits": 24, "input_scale": 2.0 ** -8,
                 "out_scale": out_scale, "requant_multiplier": mult, "requant_shift": shift,
                 "bias_shift": f, "weight_bits": 8}
        g = graph_of([value("x", [3]), value("y", [2])],
                     [input_node([3]), {"name": "y", "op": "linear", "module": "m",
                                        "inputs": ["x"], "outputs": ["y"],
                                        "params": {"weight": "w", "bias": "b"}, "attrs": attrs}],
                     ["y"])
        codes = [[1000, -2000, 30000], [7, 0, -1], [2 ** 23 - 1, 2 ** 23 - 1, -(2 ** 23 - 1)],
                 [0, 0, 0]]
        x = torch.tensor(codes, dtype=torch.float64) * 2.0 ** -8
        y = fixed_point.run(g, {"w": w, "b": bias}, {"x": x})["y"]
        for t in range(T):
            for c in range(2):
                acc = sum(codes[t][i] * int(w[c, i]) for i in range(3)) * 2 ** f + int(bias[c])
                want = reference_requantize(acc, mult[c], shift + f, 24) * out_scale
                self.assertEqual(float(y[t, c]), want)


class UnsupportedOpsAreRefusedByName(unittest.TestCase):
    def test_cuba_lif_is_named(self):
        g = graph_of([value("x", [1]), value("s", [1], "spike")],
                     [input_node([1]), {"name": "n", "op": "cuba_lif", "module": "m",
                                        "inputs": ["x"], "outputs": ["s"], "params": {},
                                        "attrs": {"fixed_point": True}}], ["s"])
        with self.assertRaisesRegex(fixed_point.UnsupportedOp, "'n': op 'cuba_lif'"):
            fixed_point.run(g, {}, {"x": torch.zeros(T, 1)})

    def test_a_float_node_is_refused(self):
        g = graph_of([value("x", [1]), value("y", [1])],
                     [input_node([1]), {"name": "y", "op": "negate", "module": "m",
                                        "inputs": ["x"], "outputs": ["y"], "params": {},
                                        "attrs": {}}], ["y"])
        with self.assertRaisesRegex(ValueError, "not a fixed-point node"):
            fixed_point.run(g, {}, {"x": torch.zeros(T, 1)})


if __name__ == "__main__":
    unittest.main()
