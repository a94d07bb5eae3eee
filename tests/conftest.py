"""Shared fixtures: configs composed by Hydra exactly as the entry points compose them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir

from a1_softmix.config import CONF_DIR, batch_spec, register_configs

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parent.parent
register_configs()


def make_cfg(*overrides: str, config_name: str = "config"):
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose(config_name=config_name, overrides=list(overrides))


def make_spec(*overrides: str, num_envs: int = 4, seed: int = 0):
    cfg = make_cfg("+task=velocity", *overrides)
    return batch_spec(cfg, num_envs, seed)


def run_module(module: str, *args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``python -m module args`` in cwd (a scratch dir holding conf/ via the package)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


@pytest.fixture
def cfg_factory():
    return make_cfg


@pytest.fixture
def spec_factory():
    return make_spec
