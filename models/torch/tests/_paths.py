"""Shared test paths: puts models/torch on sys.path; locates the shared golden data."""
import os
import sys

TORCH_DIR = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
MODELS_DIR = os.path.normpath(os.path.join(TORCH_DIR, ".."))
REPO_DIR = os.path.normpath(os.path.join(MODELS_DIR, ".."))
GOLDEN_DIR = os.environ.get("NEUROTILE_GOLDEN_DIR", "/work/shared/data/golden")
if TORCH_DIR not in sys.path:
    sys.path.insert(0, TORCH_DIR)


def config_path(name):
    return os.path.join(MODELS_DIR, f"{name}.json")


def golden_path(name):
    """Path of a golden file, or None when the shared data folder is absent."""
    path = os.path.join(GOLDEN_DIR, name)
    return path if os.path.exists(path) else None


def skip_message(name):
    return (f"shared golden data {os.path.join(GOLDEN_DIR, name)} not found; "
            f"set NEUROTILE_GOLDEN_DIR to the folder holding it")
