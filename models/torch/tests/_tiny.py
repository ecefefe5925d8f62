"""A seeded synthetic tiny model and observation, shared by the model tests (built once)."""
import copy
import functools

import torch

import _paths
from spike_vla import build_model, load_config
from synthetic import init_synthetic, synthetic_observation

SEED = 11


@functools.lru_cache(maxsize=None)
def _tiny_state_dict():
    config, text = load_config(_paths.config_path("tiny"))
    torch.manual_seed(SEED)
    model = build_model(config)
    init_synthetic(model, config, SEED)
    return config, text, {k: v.clone() for k, v in model.state_dict().items()}


def tiny_config():
    config, text, _ = _tiny_state_dict()
    return copy.deepcopy(config), text


def tiny_state_dict():
    return {k: v.clone() for k, v in _tiny_state_dict()[2].items()}


def tiny_model(precision="float32", state_dict=None):
    config, _ = tiny_config()
    return build_model(config, state_dict=state_dict or tiny_state_dict(), precision=precision)


def tiny_observation(seed=5, precision="float32"):
    config, _ = tiny_config()
    obs = synthetic_observation(config, torch.Generator().manual_seed(seed))
    dtype = torch.float64 if precision == "float64" else torch.float32
    return {k: (v.to(dtype) if torch.is_floating_point(v) else v) for k, v in obs.items()}
