import unittest

import numpy as np
import torch

import _paths  # noqa: F401  (puts models/torch on sys.path)
import fixed_point_check

GRAPH = {"nodes": [{"op": "linear", "outputs": ["h"]}, {"op": "lif", "outputs": ["s"]},
                   {"op": "multispike", "outputs": ["n"]}, {"op": "tanh", "outputs": ["actions"]}],
         "outputs": ["actions"], "values": [{"name": x} for x in ["h", "s", "n", "actions"]]}


class ComparisonNamesEveryDifference(unittest.TestCase):
    def test_neuron_values_are_the_neuron_layers_and_the_outputs(self):
        self.assertEqual(fixed_point_check.compared_values(GRAPH, "neurons"), ["s", "n", "actions"])
        self.assertEqual(fixed_point_check.compared_values(GRAPH, "all"),
                         ["h", "s", "n", "actions"])

    def test_one_changed_element_and_an_absent_value_are_reported(self):
        ours = {"s": torch.tensor([0.0, 1.0, 1.0], dtype=torch.float64),
                "actions": torch.tensor([0.25], dtype=torch.float64)}
        theirs = {"s": np.array([0.0, 1.0, 0.0]), "actions": np.array([0.25]),
                  "n": np.array([2.0])}
        bad = fixed_point_check.differences(GRAPH, ours, theirs, ["s", "n", "actions"])
        self.assertEqual(bad["s"], (1, 3, 2, 1.0, 0.0))
        self.assertIn("absent in the twin", bad["n"][0])
        self.assertNotIn("actions", bad)


if __name__ == "__main__":
    unittest.main()
