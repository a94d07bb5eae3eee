"""ONNX as a policy format: a policy.onnx computes what its actor computes, carries its layout,
and evaluates on the protocol to the same numbers as its TorchScript twin."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from a1_softmix import observations, onnx_policy
from a1_softmix.control.stack import stack_layout
from a1_softmix.policy import read_actor, tensor_policy
from tests.conftest import ROOT, run_module

COMMITTED = sorted((ROOT / "results" / "runs").glob("*/seed1/policy.onnx"))
VELOCITY = ROOT / "results" / "runs" / "velocity_flat_proposed" / "seed1"


def _actor(run):
    """The run's config, its policy.pt as torch.jit.load runs it (the oracle: only tests run a
    TorchScript file), and the actor the project rebuilds from that file's weights."""
    cfg = OmegaConf.load(run / "config.yaml")
    module = torch.jit.load(str(run / "policy.pt")).eval()
    actor = read_actor(run / "policy.pt", observations.OBS_DIM, stack_layout(cfg.controller).action_dim,
                       OmegaConf.to_container(cfg.train.actor, resolve=True))
    return cfg, module, actor


@pytest.mark.parametrize("onnx", COMMITTED, ids=[p.parent.parent.name for p in COMMITTED])
def test_each_committed_onnx_policy_carries_its_layout_and_acts_as_its_torchscript_twin(onnx):
    cfg, module, actor = _actor(onnx.parent)
    meta = onnx_policy.metadata(onnx)
    assert [k for k, _ in meta["observation"]] == [t.__name__ for t in observations.TERMS]
    assert meta["obs_dim"] == observations.OBS_DIM
    assert meta["action"] == [[k, w] for k, w in stack_layout(cfg.controller).parts if w]
    assert onnx_policy.check(onnx, module, onnx_policy.sample_observations(actor, n=256, seed=3)) <= onnx_policy.ATOL


@pytest.mark.parametrize("run", [p.parent for p in COMMITTED], ids=[p.parent.parent.name for p in COMMITTED])
def test_the_actor_rebuilt_from_a_policy_pts_weights_acts_as_the_torchscript_file_to_the_bit(run):
    # so that evaluating policy.pt as data gives every committed evaluation's numbers unchanged
    _, module, actor = _actor(run)
    forward = tensor_policy(actor)
    for n in (1, 64):
        x = torch.from_numpy(onnx_policy.sample_observations(actor, n=n, seed=n))
        with torch.inference_mode():
            assert torch.equal(forward(x), module(x))


def test_the_export_check_refuses_a_file_that_computes_something_else(tmp_path):
    _, module, actor = _actor(VELOCITY)
    path = onnx_policy.export(actor, tmp_path / "policy.onnx", {"obs_dim": "84"})
    obs = onnx_policy.sample_observations(actor, n=32)
    assert onnx_policy.check(path, module, obs) < 1e-5
    with pytest.raises(onnx_policy.ExportError, match="policy.onnx: onnxruntime's actions differ"):
        onnx_policy.check(path, lambda x: module(x) + 2e-5, obs)  # just past ATOL
    assert [p.name for p in tmp_path.iterdir()] == ["policy.onnx"]  # one file, no external data


def test_an_onnx_policy_refuses_a_controller_of_another_action_size():
    from a1_softmix.errors import ConfigError

    with pytest.raises(ConfigError, match="gives 38 actions; this controller needs 84 and 12"):
        onnx_policy.load(VELOCITY / "policy.onnx", observations.OBS_DIM, 12)


def test_an_onnx_policy_evaluates_to_the_return_of_its_torchscript_twin(tmp_path):
    run = tmp_path / "velocity_flat_proposed" / "seed1"
    run.mkdir(parents=True)
    for f in ("config.yaml", "policy.pt", "policy.onnx"):
        shutil.copy2(VELOCITY / f, run / f)
    got = {}
    for f in ("policy.pt", "policy.onnx"):
        r = run_module("a1_softmix.evaluate", f"checkpoint={run / f}", "eval.num_envs=2", "eval.episode_s=1",
                       "eval.num_workers=1", "eval.traces=false", f"hydra.run.dir={tmp_path / f}", cwd=tmp_path)
        assert r.returncode == 0, r.stderr[-2000:]
        got[f] = json.loads((tmp_path / f / "metrics.json").read_text())
    assert got["policy.onnx"]["checkpoint"].endswith("policy.onnx")
    assert got["policy.onnx"]["mean_return"] == pytest.approx(got["policy.pt"]["mean_return"], abs=1e-4)
    assert got["policy.onnx"]["mean_return"] > 1.0  # it walked: not two zero returns agreeing
    assert np.isfinite(got["policy.onnx"]["vx_rmse"])
