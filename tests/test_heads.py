"""A trunk with a head per controller group (a1_softmix/heads.py): the heads' outputs land on
their own action slots, each head has its own depth, and both exports compute what it does."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf
from tensordict import TensorDict

from a1_softmix import heads, onnx_policy
from a1_softmix.control.stack import stack_layout
from a1_softmix.errors import ConfigError
from a1_softmix.observations import OBS_DIM
from tests.conftest import ROOT, make_cfg

GROUP_HEADS = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "actor" / "group_heads.yaml"))


def _model(controller: str = "proposed", **over):
    cfg = make_cfg("+task=dash", f"controller={controller}")
    layout = stack_layout(cfg.controller)
    actor = {**OmegaConf.to_container(cfg.train.actor, resolve=True), **GROUP_HEADS, **over}
    actor = heads.actor_config(actor, layout)
    probe = TensorDict({"policy": torch.zeros(1, OBS_DIM)}, batch_size=[1])
    kw = {k: v for k, v in actor.items() if k != "class_name"}
    return heads.GroupHeadsModel(probe, {"actor": ["policy"]}, "actor", layout.action_dim, **kw), layout


def test_the_groups_are_each_members_actions_and_its_groups_logits():
    layout = stack_layout(make_cfg("+task=dash").controller)  # joint_position, ik, torque, 2 logits
    g = heads.action_groups(layout)
    assert g == {"position": list(range(0, 24)) + [36], "torque": list(range(24, 36)) + [37]}


def test_each_heads_outputs_land_on_its_own_action_slots():
    model, layout = _model()
    with torch.no_grad():
        for p in model.mlp.parameters():
            p.zero_()
        torch.nn.init.constant_(model.mlp.heads[0][-1].bias, 1.0)   # position (groups sorted by name)
        torch.nn.init.constant_(model.mlp.heads[1][-1].bias, -2.0)  # torque
    out = model(TensorDict({"policy": torch.randn(3, OBS_DIM)}, batch_size=[3]))
    g = heads.action_groups(layout)
    assert torch.all(out[:, g["position"]] == 1.0) and torch.all(out[:, g["torque"]] == -2.0)


def test_the_torque_head_is_one_layer_deeper_than_the_position_head():
    model, _ = _model()
    linear = [sum(isinstance(m, torch.nn.Linear) for m in h) for h in model.mlp.heads]
    assert linear == [2, 3]  # position [64] + out, torque [64, 64] + out
    assert [m.out_features for m in model.mlp.trunk if isinstance(m, torch.nn.Linear)] == [256, 128]


def test_both_exports_compute_what_the_model_computes(tmp_path):
    model, layout = _model(controller="proposed_foot_force")
    model.eval()
    x = torch.randn(16, OBS_DIM)
    with torch.no_grad():
        want = model(TensorDict({"policy": x}, batch_size=[16]))
        jit = torch.jit.script(model.as_jit())
        assert torch.allclose(jit(x), want, atol=1e-6)
    path = onnx_policy.export(model, tmp_path / "policy.onnx", {})
    assert onnx_policy.check(path, lambda o: jit(o), x.numpy()) < onnx_policy.ATOL


def test_a_head_missing_for_a_group_is_one_config_error():
    with pytest.raises(ConfigError, match="train.actor.head_dims: no head for torque"):
        _model(head_dims={"position": [64]})
