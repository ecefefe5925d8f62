import unittest

import torch

import _paths  # noqa: F401
from _tiny import tiny_config, tiny_observation, tiny_state_dict
from fuse import fuse_sie_state_dict
from spike_vla import build_model

SPIKE_STAGES = ("q_v", "v_v", "k_l", "v_l", "wta_v", "wta_l", "spike_act.q", "spike_act.k", "spike_act.v",
                "spike_act.wta", "in_spikes", "ctx_spikes", "attention.q", "attention.k", "attention.v")


class TrainingFormEqualsFusedForm(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.config, _ = tiny_config()
        cls.train_sd = tiny_state_dict()
        cls.obs = tiny_observation(precision="float64")

    def _run(self, sd):
        model = build_model(self.config, state_dict=sd, precision="float64")
        with torch.no_grad():
            return model(self.obs, return_intermediates=True), model

    def test_fused_form_is_detected_from_the_missing_H2_keys(self):
        fused = fuse_sie_state_dict(self.train_sd, "sie.bert.")
        self.assertFalse(any(k.endswith(".H2") or k.endswith(".H3") for k in fused))
        self.assertIn("sie.bert.H1", fused)
        self.assertTrue(build_model(self.config, state_dict=fused).sie.fused)
        self.assertFalse(build_model(self.config, state_dict=self.train_sd).sie.fused)

    def test_in_float64_every_spike_is_identical_and_outputs_agree(self):
        fused = fuse_sie_state_dict(self.train_sd, "sie.bert.", out_dtype=torch.float64)
        (a_train, v_train), _ = self._run(self.train_sd)
        (a_fused, v_fused), m = self._run(fused)
        self.assertTrue(m.sie.fused)
        compared = 0
        for name, value in v_train.items():
            if any(s in name for s in SPIKE_STAGES):
                self.assertTrue(torch.equal(value, v_fused[name]), f"spikes of {name} differ")
                compared += 1
        self.assertGreater(compared, 20)
        self.assertGreater(sum(v_train[n].sum().item() for n in v_train if "in_spikes" in n), 0)
        z_err = (v_train["sie.z_text"] - v_fused["sie.z_text"]).abs().max().item()
        self.assertLess(z_err, 1e-9)
        self.assertLess((a_train - a_fused).abs().max().item(), 1e-12)

    def test_float32_fold_rounds_once_from_float64_products(self):
        f32 = fuse_sie_state_dict(self.train_sd, "sie.bert.", out_dtype=torch.float32)
        f64 = fuse_sie_state_dict(self.train_sd, "sie.bert.", out_dtype=torch.float64)
        key = "sie.bert.encoder.layer.0.attention.self.value.weight"
        self.assertEqual(f32[key].dtype, torch.float32)
        self.assertTrue(torch.equal(f32[key], f64[key].to(torch.float32)))
        self.assertTrue(torch.equal(f32["sie.bert.H1"], self.train_sd["sie.bert.H1"]))

    def test_fusing_a_fused_state_dict_is_refused(self):
        fused = fuse_sie_state_dict(self.train_sd, "sie.bert.")
        with self.assertRaisesRegex(ValueError, "already fused"):
            fuse_sie_state_dict(fused, "sie.bert.")


if __name__ == "__main__":
    unittest.main()
