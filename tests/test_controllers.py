"""Low-level controllers and the stack that mixes them, on hand-computed numbers."""

from __future__ import annotations

import uuid
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from a1_softmix import kinematics, robot
from a1_softmix.control import base
from a1_softmix.control.ik import IKController
from a1_softmix.control.joint_position import JointPositionController
from a1_softmix.control.stack import LOGIT_CLIP, ControllerStack, PDGains, StackConfig, stack_layout
from a1_softmix.control.torque import TorqueController
from a1_softmix.errors import ConfigError
from a1_softmix.sim.state import RobotState

CONF = Path(__file__).resolve().parent.parent / "conf" / "controller"
DT = 0.005
KP, KD = 55.0, 2.0  # the paper's PD gains, written out
TAU_MAX = np.tile([20.0, 55.0, 55.0], 4)
STAND = np.tile([0.0, 0.9, -1.8], 4)
# Weight left on the "off" member at a logit of ±10: 1 - sigmoid(10) = 4.54e-5.
EPS = 1.0 - 1.0 / (1.0 + np.exp(-10.0))


def _cfg(name: str, **overrides):
    cfg = OmegaConf.load(CONF / f"{name}.yaml")
    for k, v in overrides.items():
        cfg[k] = v
    return cfg


def _state(q, dq=None, n=1) -> RobotState:
    s = RobotState.zeros(n)
    s.q[:] = q
    s.dq[:] = 0.0 if dq is None else dq
    return s


def _pd(q_star, q, dq):
    return KP * (np.asarray(q_star) - q) - KD * np.asarray(dq)


# --- single controllers ------------------------------------------------------------
def test_torque_controller_full_action_gives_the_urdf_effort_limits():
    c = TorqueController(2, TorqueController.Params(), DT)
    s = RobotState.zeros(2)
    c.process(np.ones((2, 12)), s)
    np.testing.assert_array_equal(c.output(s), np.tile([20.0, 55.0, 55.0] * 4, (2, 1)))
    c.process(-np.ones((2, 12)), s)
    np.testing.assert_array_equal(c.output(s), -np.tile([20.0, 55.0, 55.0] * 4, (2, 1)))
    c.process(np.full((2, 12), 0.5), s)
    np.testing.assert_allclose(c.output(s), np.tile([10.0, 27.5, 27.5] * 4, (2, 1)))


def test_joint_position_controller_zero_action_is_the_standing_pose():
    c = JointPositionController(3, JointPositionController.Params(), DT)
    s = RobotState.zeros(3)
    c.process(np.zeros((3, 12)), s)
    np.testing.assert_allclose(c.output(s), np.tile([0.0, 0.9, -1.8] * 4, (3, 1)), atol=1e-15)
    np.testing.assert_allclose(c.output(s)[0], robot.DEFAULT_JOINT_POS, atol=1e-15)


def test_joint_position_controller_full_action_reaches_the_configured_low_and_high():
    p = JointPositionController.Params(low=[-0.5, 0.2, -2.5], high=[0.6, 1.5, -1.0])
    c = JointPositionController(1, p, DT)
    s = RobotState.zeros(1)
    c.process(-np.ones((1, 12)), s)
    np.testing.assert_allclose(c.output(s)[0], np.tile([-0.5, 0.2, -2.5], 4), atol=1e-15)
    c.process(np.ones((1, 12)), s)
    np.testing.assert_allclose(c.output(s)[0], np.tile([0.6, 1.5, -1.0], 4), atol=1e-15)
    c.process(np.full((1, 12), 0.5), s)  # 3/4 of the way
    np.testing.assert_allclose(c.output(s)[0], np.tile([0.325, 1.175, -1.375], 4), atol=1e-15)


def test_joint_position_controller_default_box_saturates_at_the_urdf_limits():
    """Defaults: hip ±0.8, thigh -0.1..1.9, calf -2.7..-0.9; the calf ends lie just
    beyond the URDF calf range (-2.6965..-0.9163), so they are clipped to it."""
    c = JointPositionController(1, JointPositionController.Params(), DT)
    s = RobotState.zeros(1)
    c.process(-np.ones((1, 12)), s)
    np.testing.assert_allclose(c.output(s)[0], np.tile([-0.8, -0.1, -2.69653369433], 4), atol=1e-12)
    c.process(np.ones((1, 12)), s)
    np.testing.assert_allclose(c.output(s)[0], np.tile([0.8, 1.9, -0.916297857297], 4), atol=1e-12)


def test_ik_controller_box_centre_is_a_quarter_metre_below_each_hip():
    c = IKController(1, IKController.Params(), DT)
    # Table II centre, paper frame (x right, y down, z fwd) = (0, 0.25, 0)
    np.testing.assert_allclose(c.foot_targets(np.zeros((1, 12)))[0], np.tile([0.0, 0.0, -0.25], (4, 1)), atol=1e-15)
    s = RobotState.zeros(1)
    c.process(np.zeros((1, 12)), s)
    q = c.output(s)
    assert np.all(q >= robot.JOINT_LOWER) and np.all(q <= robot.JOINT_UPPER)
    np.testing.assert_allclose(kinematics.leg_fk(q)[0], np.tile([0.0, 0.0, -0.25], (4, 1)), atol=1e-6)


def test_ik_controller_maps_box_corners_from_the_paper_frame_to_the_hip_frame():
    c = IKController(1, IKController.Params(), DT)
    # paper (x, y, z) = (-0.3, 0.15, -0.3) -> hip (x=z, y=-x, z=-y) = (-0.3, 0.3, -0.15)
    np.testing.assert_allclose(c.foot_targets(-np.ones((1, 12)))[0], np.tile([-0.3, 0.3, -0.15], (4, 1)), atol=1e-15)
    np.testing.assert_allclose(c.foot_targets(np.ones((1, 12)))[0], np.tile([0.3, -0.3, -0.35], (4, 1)), atol=1e-15)
    # per-leg ordering: leg RR (index 2) paper-x action +1, all else 0
    a = np.zeros((1, 12))
    a[0, 6] = 1.0
    t = c.foot_targets(a)[0]
    np.testing.assert_allclose(t[2], [0.0, -0.3, -0.25], atol=1e-15)
    np.testing.assert_allclose(t[[0, 1, 3]], np.tile([0.0, 0.0, -0.25], (3, 1)), atol=1e-15)


def test_ik_controller_reachable_targets_are_met_through_leg_fk():
    """Toe targets inside the box, >= l0 below the hip, within the calf limit's reach."""
    c = IKController(64, IKController.Params(), DT)
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, size=(64, 4, 3))
    a[..., 0] *= 0.15  # paper x within ±0.045 m (inward targets need hip roll > 0.8)
    a[..., 1] = rng.uniform(-0.6, 0.2, size=(64, 4))  # paper y (down) 0.19 .. 0.27 m
    a[..., 2] *= 0.3  # paper z within ±0.09 m
    a = a.reshape(64, 12)
    s = RobotState.zeros(64)
    c.process(a, s)
    np.testing.assert_allclose(kinematics.leg_fk(c.output(s)), c.foot_targets(a), atol=1e-6)


# --- the PD converter -------------------------------------------------------------
def test_pd_converter_by_hand():
    stack = ControllerStack(_cfg("joint_pd"), 1, DT)
    stack.process(np.zeros((1, 12)), RobotState.zeros(1))  # q* = (0, 0.9, -1.8)
    s = _state(np.tile([0.1, 0.8, -1.7], 4), np.tile([1.0, -2.0, 0.5], 4))
    # 55*(0-0.1) - 2*1 = -7.5; 55*(0.9-0.8) - 2*(-2) = 9.5; 55*(-1.8+1.7) - 2*0.5 = -6.5
    np.testing.assert_allclose(stack.torque(s)[0], np.tile([-7.5, 9.5, -6.5], 4), atol=1e-12)


def test_pd_converter_clips_to_the_torque_limits():
    stack = ControllerStack(_cfg("joint_pd"), 1, DT)
    stack.process(np.zeros((1, 12)), RobotState.zeros(1))
    s = _state(np.tile([1.0, -0.5, -0.5], 4))
    # unclipped: 55*(-1) = -55, 55*1.4 = 77, 55*(-1.3) = -71.5
    np.testing.assert_allclose(stack.torque(s)[0], np.tile([-20.0, 55.0, -55.0], 4), atol=1e-12)


def test_hybrid_clips_the_summed_torque_once_not_each_part():
    stack = ControllerStack(_cfg("hybrid"), 1, DT)
    a = np.zeros((1, 24))
    a[0, 12:24] = np.tile([-1.0, 0.5, 0.0], 4)  # direct torque -20, 27.5, 0
    stack.process(a, RobotState.zeros(1))
    s = _state(STAND - np.tile([30.0 / 55.0, 0.0, 0.0], 4))  # PD hip = +30 N·m (> 20)
    # clip(30 - 20) = 10 (clipping each part first would give 20 - 20 = 0)
    np.testing.assert_allclose(stack.torque(s)[0], np.tile([10.0, 27.5, 0.0], 4), atol=1e-12)


def test_hybrid_is_pd_of_joint_target_plus_direct_torque_exactly():
    stack = ControllerStack(_cfg("hybrid"), 8, DT)
    assert stack.action_dim == 24
    rng = np.random.default_rng(1)
    a_jp = rng.uniform(-1, 1, (8, 12))
    a_t = rng.uniform(-1, 1, (8, 12))
    stack.process(np.concatenate([a_jp, a_t], axis=1), RobotState.zeros(8))
    q = STAND + rng.uniform(-0.05, 0.05, (8, 12))
    dq = rng.uniform(-1, 1, (8, 12))
    # joint target by hand: low + (a+1)/2 (high-low), low (-0.8,-0.1,-2.7), high (0.8,1.9,-0.9)
    low, high = np.tile([-0.8, -0.1, -2.7], 4), np.tile([0.8, 1.9, -0.9], 4)
    q_jp = np.clip(low + 0.5 * (a_jp + 1) * (high - low), robot.JOINT_LOWER, robot.JOINT_UPPER)
    expected = np.clip(_pd(q_jp, q, dq) + a_t * TAU_MAX, -TAU_MAX, TAU_MAX)
    np.testing.assert_allclose(stack.torque(_state(q, dq, 8)), expected, rtol=0, atol=1e-12)


# --- one-hot weights reduce the proposed mix to one controller -------------------------
@pytest.fixture
def proposed_case():
    n = 4
    rng = np.random.default_rng(2)
    a_jp = rng.uniform(-0.5, 0.5, (n, 12))
    a_ik = rng.uniform(-0.3, 0.3, (n, 12))
    a_t = rng.uniform(-1, 1, (n, 12))
    q = STAND + rng.uniform(-0.1, 0.1, (n, 12))
    dq = rng.uniform(-1, 1, (n, 12))
    # independent single controllers
    s0 = RobotState.zeros(n)
    jp = JointPositionController(n, JointPositionController.Params(), DT)
    jp.process(a_jp, s0)
    ik = IKController(n, IKController.Params(), DT)
    ik.process(a_ik, s0)
    singles = {
        "joint_position": np.clip(_pd(jp.output(s0), q, dq), -TAU_MAX, TAU_MAX),
        "ik": np.clip(_pd(ik.output(s0), q, dq), -TAU_MAX, TAU_MAX),
        "torque": a_t * TAU_MAX,
    }
    return n, (a_jp, a_ik, a_t), _state(q, dq, n), singles


@pytest.mark.parametrize(
    "only, logit_pos, logit_tau",
    [("joint_position", +LOGIT_CLIP, -LOGIT_CLIP), ("ik", -LOGIT_CLIP, -LOGIT_CLIP), ("torque", 0.0, +LOGIT_CLIP)],
)
def test_one_hot_weights_reduce_the_proposed_mix_to_a_single_controller(proposed_case, only, logit_pos, logit_tau):
    n, (a_jp, a_ik, a_t), s, singles = proposed_case
    stack = ControllerStack(_cfg("proposed"), n, DT)
    assert stack.action_dim == 38
    logits = np.tile([logit_pos, logit_tau], (n, 1))
    stack.process(np.concatenate([a_jp, a_ik, a_t, logits], axis=1), RobotState.zeros(n))
    tau = stack.torque(s)
    # the leftover weight (4.5e-5) times torques/targets of order 100 N·m
    tol = 3 * EPS * 110.0
    np.testing.assert_allclose(tau, singles[only], atol=tol)
    for other, t in singles.items():  # the other controllers really differ
        if other != only:
            assert np.abs(t - singles[only]).max() > 100 * tol


def test_soft_weights_are_the_sigmoid_of_the_logits():
    stack = ControllerStack(_cfg("proposed"), 2, DT)
    a = np.zeros((2, 38))
    a[:, 36] = [0.0, 2.0]  # joint_position vs ik
    a[:, 37] = [-1.0, 30.0]  # torque vs pd; 30 is clipped to LOGIT_CLIP = 10
    stack.process(a, RobotState.zeros(2))
    w = stack.weights()
    sig = lambda x: 1.0 / (1.0 + np.exp(-x))  # noqa: E731
    np.testing.assert_allclose(w["joint_position"], [0.5, sig(2.0)], atol=1e-12)
    np.testing.assert_allclose(w["ik"], [0.5, 1 - sig(2.0)], atol=1e-12)
    np.testing.assert_allclose(w["torque"], [sig(-1.0), sig(10.0)], atol=1e-12)
    np.testing.assert_allclose(w["pd"], [1 - sig(-1.0), 1 - sig(10.0)], atol=1e-12)


def test_leg_granularity_weights_each_leg_separately(proposed_case):
    n, (a_jp, a_ik, a_t), s, singles = proposed_case
    stack = ControllerStack(_cfg("proposed", granularity="leg"), n, DT)
    # leg FR and RR: joint_position; FL and RL: ik; torque off on all legs
    logits = np.tile([10.0, -10.0, 10.0, -10.0, -10.0, -10.0, -10.0, -10.0], (n, 1))
    stack.process(np.concatenate([a_jp, a_ik, a_t, logits], axis=1), RobotState.zeros(n))
    tau = stack.torque(s).reshape(n, 4, 3)
    jp, ik = singles["joint_position"].reshape(n, 4, 3), singles["ik"].reshape(n, 4, 3)
    tol = 3 * EPS * 110.0
    np.testing.assert_allclose(tau[:, [0, 2]], jp[:, [0, 2]], atol=tol)
    np.testing.assert_allclose(tau[:, [1, 3]], ik[:, [1, 3]], atol=tol)
    # the per-leg weights the figures read: w_pos 1 on FR and RR, 0 on FL and RL (to EPS)
    w = stack.weights()
    assert [round(float(w[f"joint_position@{leg}"][0]), 4) for leg in ("FR", "FL", "RR", "RL")] == [1.0, 0.0, 1.0, 0.0]
    assert w["joint_position"][0] == pytest.approx(0.5, abs=1e-4)  # their mean over the robot
    assert list(w) == list(stack_layout(_cfg("proposed", granularity="leg")).weight_names)



def test_joint_granularity_weights_each_joint_separately(proposed_case):
    n, (a_jp, a_ik, a_t), s, singles = proposed_case
    stack = ControllerStack(_cfg("proposed", granularity="joint"), n, DT)
    # joint i: joint_position where i is even, ik where odd; the torque path off on every joint
    pos = np.where(np.arange(12) % 2 == 0, 10.0, -10.0)
    logits = np.tile(np.concatenate([pos, np.full(12, -10.0)]), (n, 1))
    stack.process(np.concatenate([a_jp, a_ik, a_t, logits], axis=1), RobotState.zeros(n))
    tau = stack.torque(s)
    tol = 3 * EPS * 110.0
    np.testing.assert_allclose(tau[:, 0::2], singles["joint_position"][:, 0::2], atol=tol)
    np.testing.assert_allclose(tau[:, 1::2], singles["ik"][:, 1::2], atol=tol)
    assert np.abs(singles["joint_position"] - singles["ik"]).max() > 100 * tol  # the two really differ

def test_no_torque_ablation_zeroes_the_torque_path_and_gives_pd_full_weight(proposed_case):
    n, (a_jp, a_ik, a_t), s, singles = proposed_case
    stack = ControllerStack(_cfg("proposed"), n, DT, ablation="no_torque")
    logits = np.tile([0.3, 10.0], (n, 1))  # the policy asks for full torque weight
    stack.process(np.concatenate([a_jp, a_ik, a_t, logits], axis=1), RobotState.zeros(n))
    w = stack.weights()
    np.testing.assert_array_equal(w["pd"], np.ones(n))
    np.testing.assert_array_equal(w["torque"], np.zeros(n))
    np.testing.assert_array_equal(stack.members["torque"].output(s), np.zeros((n, 12)))
    # τ = PD(q*), q* = sigmoid(0.3) q_jp + (1 - sigmoid(0.3)) q_ik
    w_jp = 1.0 / (1.0 + np.exp(-0.3))
    jp = JointPositionController(n, JointPositionController.Params(), DT)
    jp.process(a_jp, s)
    ik = IKController(n, IKController.Params(), DT)
    ik.process(a_ik, s)
    q_star = w_jp * jp.output(s) + (1 - w_jp) * ik.output(s)
    np.testing.assert_allclose(stack.torque(s), np.clip(_pd(q_star, s.q, s.dq), -TAU_MAX, TAU_MAX), atol=1e-12)


def test_no_torque_ablation_on_the_hybrid_sums_nothing_but_pd():
    stack = ControllerStack(_cfg("hybrid"), 1, DT, ablation="no_torque")
    stack.process(np.concatenate([np.zeros((1, 12)), np.ones((1, 12))], axis=1), RobotState.zeros(1))
    s = _state(np.tile([0.1, 0.8, -1.7], 4))
    np.testing.assert_allclose(stack.torque(s)[0], np.tile([-5.5, 5.5, -5.5], 4), atol=1e-12)


# --- action dimensions ----------------------------------------------------------------
@pytest.mark.parametrize(
    "name, granularity, dim",
    [
        # members·12 + (K_pos - 1)·slots + (K_tau - 1)·slots
        ("proposed", "robot", 36 + 1 + 1),
        ("proposed", "leg", 36 + 4 + 4),
        ("proposed", "joint", 36 + 12 + 12),
        ("position_only", "robot", 24 + 1),  # torque group is PD alone (K = 1)
        ("position_only", "leg", 24 + 4),
        ("position_only", "joint", 24 + 12),
        ("joint_pd", "joint", 12),
        ("hybrid", "robot", 24),  # mix: sum has no logits
        ("hybrid", "joint", 24),
    ],
)
def test_granularity_sets_the_action_dim(name, granularity, dim):
    stack = ControllerStack(_cfg(name, granularity=granularity), 2, DT)
    assert stack.action_dim == dim


def test_action_layout_gives_each_member_12_values_then_each_groups_logits():
    # proposed at leg granularity: joint_position, ik, torque (12 each), then 4 logits per group
    layout = ControllerStack(_cfg("proposed", granularity="leg"), 2, DT).action_layout()
    assert {k: (v.start, v.stop) for k, v in layout.items()} == {
        "joint_position": (0, 12), "ik": (12, 24), "torque": (24, 36),
        "logits/joint_position": (36, 40), "logits/torque": (40, 44)}


# --- config errors --------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs, ablation, must_name",
    [
        (dict(members={"joint_positon": {}}), "none", ["controller.members.joint_positon", "joint_position", "ik", "torque"]),
        (dict(members={"ik": {"lo": [0, 0, 0]}}), "none", ["controller.members.ik.lo", "low", "high"]),
        (dict(mix="hard"), "none", ["controller.mix", "hard", "soft", "sum"]),
        (dict(granularity="foot"), "none", ["controller.granularity", "foot", "robot", "leg", "joint"]),
        (dict(), "no_pd", ["ablation", "no_pd", "none", "no_torque"]),
        (dict(pd=PDGains(kp=-1.0)), "none", ["controller.pd", "kp=-1.0", ">= 0"]),
        (dict(pd=PDGains(kd=-0.5)), "none", ["controller.pd", "kd=-0.5", ">= 0"]),
        (dict(members={}), "none", ["controller.members", "joint_position"]),
        (dict(members={"ik": {"low": [0, 0.2]}}), "none", ["controller.members.ik.low=[0.0, 0.2]", "3 finite numbers"]),
        (dict(members={"ik": {"low": [0, 0.3, 0], "high": [0.1, 0.2, 0.1]}}), "none",
         ["controller.members.ik", "high=[0.1, 0.2, 0.1]", "must exceed"]),
        (dict(members={"joint_position": {"low": [0, 1]}}), "none",
         ["controller.members.joint_position.low=[0, 1]", "3 finite numbers"]),
        (dict(members={"joint_position": {}, "torque": {"scale": [10, -1, 10]}}), "none",
         ["controller.members.torque.scale", "> 0"]),
        (dict(members={"mpc": {"horizon": 0}}), "none", ["controller.members.mpc.horizon=0", ">= 1"]),
        (dict(members={"mpc": {"friction": -0.5}}), "none", ["controller.members.mpc.friction=-0.5", "> 0"]),
        (dict(members={"mpc": {"weights": [1.0] * 11}}), "none", ["controller.members.mpc.weights", "12 finite"]),
        (dict(members={"mpc": {"fz_min": 300.0}}), "none", ["controller.members.mpc.fz_min=300.0", "fz_max=200.0"]),
    ],
    ids=["unknown_controller", "unknown_param", "unknown_mix", "unknown_granularity",
         "unknown_ablation", "negative_kp", "negative_kd", "no_members", "ik_low_length", "ik_high_below_low",
         "joint_position_low_length", "negative_torque_scale", "mpc_zero_horizon", "mpc_negative_friction",
         "mpc_weights_length", "mpc_fz_min_above_max"],
)
def test_bad_controller_config_raises_config_error_naming_key_and_choices(kwargs, ablation, must_name):
    with pytest.raises(ConfigError) as e:
        ControllerStack(StackConfig(**kwargs), 1, DT, ablation=ablation)
    for s in must_name:
        assert s in str(e.value), (s, str(e.value))


@pytest.mark.parametrize("gains", [dict(kp=float("nan")), dict(kd=float("nan"))])
def test_non_finite_pd_gain_raises_config_error(gains):
    with pytest.raises(ConfigError):
        ControllerStack(StackConfig(pd=PDGains(**gains)), 1, DT)


def test_controller_kind_without_converter_raises_config_error():
    name = f"test_velocity_{uuid.uuid4().hex[:8]}"
    try:

        @base.register(name)
        class _Velocity(base.Controller):
            kind = "velocity"

            @dataclass
            class Params:
                pass

            def process(self, action, state):
                pass

            def output(self, state):
                return np.zeros((self.num_envs, 12))

        with pytest.raises(ConfigError) as e:
            ControllerStack(StackConfig(members={name: {}}), 1, DT)
        msg = str(e.value)
        assert f"controller.members.{name}" in msg
        assert "velocity" in msg and "no converter" in msg
        assert "torque" in msg and "position" in msg
    finally:
        base._REGISTRY.pop(name, None)
    assert name not in base.registered()


# --- non-finite actions ---------------------------------------------------------------
@pytest.mark.parametrize("name, granularity", [("proposed", "robot"), ("proposed", "joint"), ("hybrid", "robot")])
def test_non_finite_actions_give_finite_torques_within_limits(name, granularity):
    stack = ControllerStack(_cfg(name, granularity=granularity), 5, DT)
    bad = np.array([np.nan, np.inf, -np.inf, 1e308, -1e308])
    a = np.resize(bad, (5, stack.action_dim)).copy()
    a[3] = np.nan
    stack.process(a, RobotState.zeros(5))
    s = _state(STAND, np.full(12, 0.3), 5)
    tau = stack.torque(s)
    assert np.all(np.isfinite(tau))
    assert np.all(np.abs(tau) <= TAU_MAX)
    assert np.all(np.isfinite(stack.q_star))
