"""stack_layout: a stack's action size, slices, weight and metric names, read from its config
without building a controller; it agrees with the stack built from the same config."""

from __future__ import annotations

import pytest

from a1_softmix.config import group_options
from a1_softmix.control.stack import ControllerStack, StackConfig, stack_layout
from a1_softmix.errors import ConfigError
from tests.conftest import make_cfg

DT = 0.005


def _controller(name: str, **overrides):
    cfg = make_cfg("+task=velocity", f"controller={name}").controller
    for k, v in overrides.items():
        cfg[k] = v
    return cfg


def test_proposed_per_leg_layout_by_hand():
    # joint_position, ik, torque: 12 actions each; then per group (K - 1) * 4 legs logits:
    # position group (joint_position, ik) 4, torque group (torque, pd) 4.
    layout = stack_layout(_controller("proposed", granularity="leg"))
    assert layout.parts == (("joint_position", 12), ("ik", 12), ("torque", 12),
                            ("logits/joint_position", 4), ("logits/torque", 4))
    assert layout.action_dim == 44
    assert {k: (v.start, v.stop) for k, v in layout.action_slices().items()} == {
        "joint_position": (0, 12), "ik": (12, 24), "torque": (24, 36),
        "logits/joint_position": (36, 40), "logits/torque": (40, 44)}
    # each member's mean weight, then its mean over each leg's joints (the per-leg figures)
    legs = ("FR", "FL", "RR", "RL")
    assert layout.weight_names == ("joint_position", "ik", "torque", "pd",
                                   *[f"{m}@{leg}" for m in ("joint_position", "ik", "torque", "pd") for leg in legs])
    assert layout.metric_names == () and not layout.needs_base_state


def test_hybrid_sums_without_logits_or_learned_weights():
    layout = stack_layout(_controller("hybrid"))
    assert layout.action_dim == 24 and layout.weight_names == ()
    assert list(layout.action_slices()) == ["joint_position", "torque"]


def test_mpc_takes_no_action_and_reports_its_fallback_counter():
    layout = stack_layout(_controller("mpc"))
    assert layout.action_dim == 0 and layout.action_slices() == {}
    assert layout.weight_names == () and layout.metric_names == ("mpc_qp_fallbacks",)
    assert layout.needs_base_state


@pytest.mark.parametrize("granularity", ["robot", "leg", "joint"])
@pytest.mark.parametrize("name", group_options("controller"))
def test_layout_agrees_with_the_built_stack(name, granularity):
    cfg = _controller(name, granularity=granularity)
    layout, stack = stack_layout(cfg), ControllerStack(cfg, 2, DT)
    assert layout.action_dim == stack.action_dim
    assert layout.action_slices() == stack.action_layout()
    assert layout.weight_names == tuple(stack.weights())
    assert layout.metric_names == tuple(stack.metrics())
    assert layout.needs_base_state == stack.needs_base_state


@pytest.mark.parametrize(
    "kwargs, must_name",
    [
        (dict(members={"joint_positon": {}}), ["controller.members.joint_positon", "ik", "torque"]),
        (dict(mix="hard"), ["controller.mix", "soft", "sum"]),
        (dict(granularity="foot"), ["controller.granularity", "robot", "leg", "joint"]),
        (dict(members={}), ["controller.members", "joint_position"]),
    ],
    ids=["unknown_controller", "unknown_mix", "unknown_granularity", "no_members"],
)
def test_bad_layout_config_raises_config_error_naming_the_key(kwargs, must_name):
    with pytest.raises(ConfigError) as e:
        stack_layout(StackConfig(**{"members": {"joint_position": {}}, **kwargs}))
    for s in must_name:
        assert s in str(e.value), (s, str(e.value))
