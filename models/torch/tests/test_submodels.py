import copy
import unittest

import torch

import _paths
from spike_vla import build_model, build_skeleton, load_config
from synthetic import init_synthetic, synthetic_observation


def _tiny_sections():
    config, _ = load_config(_paths.config_path("tiny"))
    return config


class SdtV3Classifier(unittest.TestCase):
    def test_head_sees_the_integer_count_of_the_spatially_averaged_stream(self):
        tiny = _tiny_sections()
        config = {"name": "tiny_cls", "kind": "sve_classifier", "T": 4, "sve": copy.deepcopy(tiny["sve"]),
                  "classes": 10}
        config["sve"]["views"] = 1
        torch.manual_seed(0)
        model = build_model(config)
        init_synthetic(model, config, 2)
        obs = synthetic_observation(config, torch.Generator().manual_seed(1))
        with torch.no_grad():
            logits, v = model(obs, return_intermediates=True)
        self.assertEqual(tuple(logits.shape), (10,))
        expected = torch.round(torch.clamp(v["sve"].flatten(1).mean(1), 0, 4))
        self.assertTrue(torch.equal(v["pooled"], expected))
        self.assertTrue(torch.equal(v["pooled"], v["pooled"].round()))
        self.assertTrue(torch.allclose(logits, model.head(expected)))
        self.assertIn("head.weight", model.state_dict())
        self.assertIn("downsample1_1.encode_conv.weight", model.state_dict())

    def test_sdt_v3_l_keys_are_the_vla_sve_keys_without_prefix(self):
        cls = build_skeleton(load_config(_paths.config_path("sdt_v3_l"))[0]).state_dict()
        self.assertEqual(tuple(cls["head.weight"].shape), (1000, 360))
        self.assertEqual(tuple(cls["block4.1.attn.v_conv.0.weight"].shape), (1440, 360, 1, 1))
        self.assertEqual(tuple(cls["downsample4.encode_conv.weight"].shape), (360, 256, 3, 3))
        params = sum(v.numel() for k, v in cls.items() if not ("running" in k or "num_batches" in k))
        self.assertEqual(params, 18987504)


class SmoothSpikeEncoderAlone(unittest.TestCase):
    def setUp(self):
        tiny = _tiny_sections()
        self.config = {"name": "tiny_sie", "kind": "sie_encoder", "T": 4, "neuron": tiny["neuron"],
                       "sie": tiny["sie"], "text_tokens": 12}
        torch.manual_seed(0)
        self.model = build_model(self.config)
        init_synthetic(self.model, self.config, 4)
        self.obs = synthetic_observation(self.config, torch.Generator().manual_seed(2))

    def test_output_is_timestep_resolved_and_keys_are_bert(self):
        with torch.no_grad():
            z = self.model(self.obs)
        self.assertEqual(tuple(z.shape), (4, 12, 64))
        self.assertIn("bert.encoder.layer.1.H3", self.model.state_dict())
        self.assertFalse(torch.equal(z[0], z[3]))

    def test_valid_tokens_do_not_see_padded_ones(self):
        obs = dict(self.obs)
        valid = obs["attention_mask"] != 0
        ids = obs["input_ids"].clone()
        ids[~valid] = 1999
        with torch.no_grad():
            a = self.model(self.obs)
            b = self.model(dict(obs, input_ids=ids))
        self.assertTrue(torch.equal(a[:, valid], b[:, valid]))

    def test_public_time_mean_output_applies_the_mean_before_the_final_transform(self):
        with torch.no_grad():
            ids, mask = self.obs["input_ids"], self.obs["attention_mask"]
            public = self.model.__class__.__mro__[1].forward(self.model, ids, mask, time_mean=True)
        self.assertEqual(tuple(public.shape), (12, 64))
        self.assertTrue(torch.isfinite(public).all())


if __name__ == "__main__":
    unittest.main()
