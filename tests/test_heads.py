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


def test_each_heads_outputs_land_on_its_own_action_slots_in_order():
    # random weights: output j of a group's head must land on that group's j-th action index
    model, layout = _model()
    torch.manual_seed(0)
    with torch.no_grad():
        for p in model.mlp.parameters():
            p.normal_()
        z = torch.randn(3, OBS_DIM)
        out, t = model.mlp(z), model.mlp.trunk(z)
        g = heads.action_groups(layout)
        for head, kind in zip(model.mlp.heads, sorted(g)):  # heads are built in sorted group order
            assert torch.equal(out[:, g[kind]], head(t))


def test_a_head_without_hidden_layers_is_one_linear_map():
    model, layout = _model(head_dims={"position": [], "torque": [64]})
    assert isinstance(model.mlp.heads[0], torch.nn.Linear) and model.mlp.heads[0].out_features == 25
    out = model(TensorDict({"policy": torch.randn(2, OBS_DIM)}, batch_size=[2]))
    assert out.shape == (2, layout.action_dim)


def test_a_controller_whose_torque_group_is_pd_alone_gets_a_position_head_only():
    # position_only: joint targets and IK blended by a logit; PD alone turns them into torque
    model, layout = _model(controller="position_only")
    assert heads.action_groups(layout) == {"position": list(range(layout.action_dim))}
    assert len(model.mlp.heads) == 1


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


def test_a_heads_policy_pt_exports_to_onnx_and_loads_for_a_rollout(tmp_path):
    # experiments.export_onnx and experiments.rollout read a heads run as the trainer wrote it:
    # policy.pt (TorchScript) beside config.yaml whose train.actor names GroupHeadsModel
    from experiments.export_onnx import export_run

    from a1_softmix.policy import load_policy

    cfg = make_cfg("+task=dash", "+actor=group_heads")
    model, layout = _model()
    model.eval()
    torch.jit.script(model.as_jit()).save(str(tmp_path / "policy.pt"))
    OmegaConf.save(cfg, tmp_path / "config.yaml")
    assert export_run(tmp_path) < onnx_policy.ATOL
    x = np.random.default_rng(0).standard_normal((4, OBS_DIM)).astype(np.float32)
    with torch.no_grad():
        want = model.as_jit()(torch.from_numpy(x)).numpy()
    for f in ("policy.pt", "policy.onnx"):
        actor_cfg = heads.actor_config(OmegaConf.to_container(cfg.train.actor, resolve=True), layout)
        np.testing.assert_allclose(load_policy(tmp_path / f, OBS_DIM, layout.action_dim, actor_cfg)(x), want,
                                   atol=1e-5)
