"""Shared fixtures: configs composed by Hydra exactly as the entry points compose them."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest


from a1_softmix.config import batch_spec, compose_config, register_configs

os.environ.setdefault("OMP_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parent.parent
register_configs()


@pytest.fixture
def standing_policy(tmp_path) -> Path:
    """An exported joint-PD velocity policy of action 0 for every observation: it holds the
    middle of each joint's range, so the robot stands."""
    return exported_policy(tmp_path / "stand.pt")


def exported_policy(path: Path, bias: float = 0.0, task: str = "velocity", code=None) -> Path:
    """The actor of ``make_cfg(f"+task={task}", "controller=joint_pd")`` exported
    as training exports it (TorchScript, rsl-rl's as_jit) to ``path``, with its last layer's
    weights zero and its biases ``bias``: every action is ``bias``, whatever it sees. ``code``:
    a TorchScript module class taking the actor, saved instead of rsl-rl's export."""
    import torch
    from omegaconf import OmegaConf

    from a1_softmix import heads
    from a1_softmix.control.stack import stack_layout
    from a1_softmix.observations import OBS_DIM
    from a1_softmix.policy import build_actor

    cfg = make_cfg(f"+task={task}", "controller=joint_pd")
    layout = stack_layout(cfg.controller)
    actor = build_actor(OBS_DIM, layout.action_dim,
                        heads.actor_config(OmegaConf.to_container(cfg.train.actor, resolve=True), layout)).eval()
    last = [m for m in actor.mlp.modules() if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        last.weight.zero_()
        last.bias.fill_(bias)
    torch.jit.script(actor.as_jit() if code is None else code(actor)).save(str(path))
    return path


def make_cfg(*overrides: str, config_name: str = "config"):
    return compose_config(overrides, config_name)


def make_spec(*overrides: str, num_envs: int = 4, seed: int = 0):
    cfg = make_cfg("+task=velocity", *overrides)
    return batch_spec(cfg, num_envs, seed)


def run_module(module: str, *args: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """Run ``python -m module args`` in cwd (a scratch dir holding conf/ via the package)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    return subprocess.run([sys.executable, "-m", module, *args], cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=timeout)


def sanity_rollout(policy_path, *overrides: str, task: str = "dash", seconds: float = 5.0, robots: int = 1):
    """Drive robots with a policy file (deterministic actions); return the per-step sanity
    trace (T, n, len(sanity.FIELDS)) and the (T, n) mask of each robot's first episode."""
    import numpy as np
    from omegaconf import OmegaConf

    from a1_softmix.envs.batch import RobotBatch, allocate
    from a1_softmix.metrics import first_episode_mask
    from a1_softmix.observations import OBS_DIM
    from a1_softmix.policy import load_policy

    cfg = make_cfg(f"+task={task}", *overrides)
    spec = batch_spec(cfg, robots, 0)
    spec.sanity = True
    buffers = allocate(spec)
    actor = OmegaConf.to_container(cfg.train.actor, resolve=True)
    policy = load_policy(policy_path, OBS_DIM, buffers["action"].shape[1], actor)
    batch = RobotBatch(spec, 0, robots, buffers)
    trace, done = [], []
    try:
        batch.reset_all()
        for _ in range(int(round(seconds / (spec.sim.dt * spec.sim.decimation)))):
            buffers["action"][:] = policy(buffers["obs"])
            batch.step()
            trace.append(buffers["sanity"].copy())
            done.append(buffers["terminated"] | buffers["timed_out"])
    finally:
        batch.close()
    return np.array(trace), first_episode_mask(np.array(done))


@pytest.fixture
def cfg_factory():
    return make_cfg


@pytest.fixture
def spec_factory():
    return make_spec


class Payload:
    """Unpickling this runs ``open(marker, "w")``: a stand-in for any code a shared file could run."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (open, (self.marker, "w"))


def crafted_checkpoint(path: Path, marker: Path, it: int = 5) -> Path:
    """An rsl-rl checkpoint with every key a real one has, whose ``infos`` carries a Payload."""
    import torch

    torch.save({"actor_state_dict": {}, "critic_state_dict": {}, "optimizer_state_dict": {}, "iter": it,
                "infos": {"note": Payload(marker)}}, path)
    return path
