import unittest

import torch

import _paths  # noqa: F401
from _tiny import tiny_config, tiny_model, tiny_observation, tiny_state_dict
from spike_vla import build_model


class TinyForward(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.model = tiny_model()
        cls.obs = tiny_observation()
        with torch.no_grad():
            cls.actions, cls.values = cls.model(cls.obs, return_intermediates=True)

    def test_actions_are_a_bounded_chunk_of_K_by_d_a(self):
        self.assertEqual(tuple(self.actions.shape), (4, 7))
        self.assertTrue(torch.isfinite(self.actions).all())
        self.assertLess(self.actions.abs().max().item(), 1.0)

    def test_named_intermediates_are_returned_with_their_shapes(self):
        v = self.values
        shapes = {"sve.view0": (32, 8, 8), "sve.view1": (32, 8, 8), "z_v": (128, 32), "sie.z_text": (4, 12, 64),
                  "z_l": (4, 12, 32), "z_s": (2, 32), "mwsf.0.m": (4, 140, 32), "mwsf.1.m": (4, 140, 32),
                  "spike_act.r": (4, 4, 142), "spike_act": (4, 7)}
        for name, shape in shapes.items():
            self.assertEqual(tuple(v[name].shape), shape, name)
        self.assertTrue(torch.equal(v["spike_act"], self.actions))

    def test_the_synthetic_tiny_model_fires_in_every_spiking_stage(self):
        for name in ("mwsf.0.q_v", "mwsf.0.k_l", "mwsf.1.v_v", "spike_act.k", "spike_act.q",
                     "sie.layer.0.attention.q", "sie.layer.1.output.in_spikes"):
            rate = self.values[name].mean().item()
            self.assertGreater(rate, 0.01, name)
            self.assertLess(rate, 0.6, name)
        self.assertGreater(self.values["mwsf.0.wta_v"].sum().item(), 0)

    def test_forward_is_deterministic_across_calls_and_rebuilds(self):
        with torch.no_grad():
            again = self.model(self.obs)
            rebuilt = tiny_model()(self.obs)
        self.assertTrue(torch.equal(again, self.actions))
        self.assertTrue(torch.equal(rebuilt, self.actions))

    def test_feeding_back_the_recorded_memory_reproduces_the_actions(self):
        with torch.no_grad():
            fed = self.model(self.obs, feeds={"mwsf.1.m": self.values["mwsf.1.m"]})
        self.assertTrue(torch.equal(fed, self.actions))

    def test_a_fed_intermediate_replaces_the_computed_one(self):
        z_text = torch.zeros_like(self.values["sie.z_text"])
        with torch.no_grad():
            _, v = self.model(self.obs, return_intermediates=True, feeds={"sie.z_text": z_text})
        self.assertTrue(torch.equal(v["sie.z_text"], z_text))
        self.assertNotIn("sie.layer.0", v)  # the SIE did not run
        self.assertFalse(torch.equal(v["z_l"], self.values["z_l"]))

    def test_a_feed_naming_no_intermediate_is_refused(self):
        with self.assertRaisesRegex(ValueError, "name no intermediate"):
            self.model(self.obs, feeds={"mwsf.9.m": torch.zeros(1)})

    def test_actions_do_not_depend_on_the_ids_of_padded_tokens(self):
        obs = dict(self.obs)
        ids = obs["input_ids"].clone()
        pad = obs["attention_mask"] == 0
        self.assertTrue(pad.any())
        ids[pad] = 2023
        obs["input_ids"] = ids
        with torch.no_grad():
            self.assertTrue(torch.equal(self.model(obs), self.actions))

    def test_actions_depend_on_the_image_and_the_state(self):
        with torch.no_grad():
            other_image = dict(self.obs, images=self.obs["images"].flip(-1))
            other_state = dict(self.obs, state=self.obs["state"] + 1.0)
            self.assertFalse(torch.equal(self.model(other_image), self.actions))
            self.assertFalse(torch.equal(self.model(other_state), self.actions))

    def test_float64_precision_runs_in_float64(self):
        model = tiny_model("float64")
        with torch.no_grad():
            a = model(tiny_observation(precision="float64"))
        self.assertEqual(a.dtype, torch.float64)
        self.assertLess((a - self.actions.double()).abs().max().item(), 0.2)


class CheckpointContract(unittest.TestCase):
    def test_keys_follow_the_public_sdt_v3_and_smoothspike_names(self):
        sd = tiny_state_dict()
        expected = {
            "sve.downsample1_1.encode_conv.bias": (32,),
            "sve.ConvBlock1_1.0.Conv.dwconv.0.weight": (64, 1, 7, 7),
            "sve.block3.0.conv.dwconv.0.weight": (64, 1, 3, 3),
            "sve.block3.0.attn.v_conv.0.weight": (128, 32, 1, 1),
            "sve.block3.0.attn.proj_conv.1.running_var": (32,),
            "sve.block3.0.mlp.fc1_conv.weight": (128, 32, 1),
            "sve.block3.0.mlp.fc1_conv.bias": (128,),
            "sie.bert.H1": (64, 64),
            "sie.bert.encoder.layer.1.H3": (4, 64, 64),
            "sie.bert.encoder.layer.1.attention.H2": (64, 64),
            "sie.bert.encoder.layer.0.attention.self.vn.weight": (64,),
            "sie.bert.encoder.layer.0.intermediate.LayerNorm.weight": (64,),
            "sie.bert.LayerNorm.weight": (64,),
            "state_enc.linear.weight": (64, 8),
            "mwsf.1.gamma": (32,),
            "spike_act.action_tokens": (4, 32),
            "spike_act.out.weight": (7, 32),
        }
        for k, shape in expected.items():
            self.assertEqual(tuple(sd[k].shape), shape, k)
        for absent in ("sve.block3.0.attn.q_conv.0.bias", "sve.ConvBlock1_1.0.conv1.bias", "sve.head.weight",
                       "sie.bert.pooler.dense.weight", "sie.bert.embeddings.position_ids"):
            self.assertNotIn(absent, sd)

    def test_a_state_dict_with_a_wrong_shape_or_missing_key_is_refused_by_name(self):
        config, _ = tiny_config()
        sd = tiny_state_dict()
        sd["mwsf.0.gamma"] = torch.ones(3)
        with self.assertRaisesRegex(ValueError, "mwsf.0.gamma"):
            build_model(config, state_dict=sd)
        sd = tiny_state_dict()
        del sd["spike_act.out.bias"]
        with self.assertRaisesRegex(ValueError, "spike_act.out.bias"):
            build_model(config, state_dict=sd)

    def test_num_batches_tracked_may_be_absent(self):
        config, _ = tiny_config()
        sd = {k: v for k, v in tiny_state_dict().items() if not k.endswith("num_batches_tracked")}
        build_model(config, state_dict=sd)


if __name__ == "__main__":
    unittest.main()
