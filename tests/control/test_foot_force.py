"""The foot-force controller (a fourth low-level controller, issue 41): its law against an
independent oracle (virtual work through a finite-difference Jacobian of leg_fk), its force map,
its checks, and the four-controller mix it joins."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from a1_softmix import kinematics, robot
from a1_softmix.control.foot_force import FootForceController
from a1_softmix.control.stack import ControllerStack, stack_layout
from a1_softmix.errors import ConfigError
from a1_softmix.sim.state import RobotState

CONF = Path(__file__).resolve().parents[2] / "conf" / "controller"


def _ctrl(**params) -> FootForceController:
    return FootForceController(1, FootForceController.Params(**params), 0.0025)


def _fd_jacobian(q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """(4, 3, 3) d toe / d q per leg by central differences of leg_fk (the oracle)."""
    J = np.zeros((4, 3, 3))
    for leg in range(4):
        for j in range(3):
            dq = np.zeros(12)
            dq[3 * leg + j] = h
            J[leg, :, j] = (kinematics.leg_fk(q + dq)[leg] - kinematics.leg_fk(q - dq)[leg]) / (2 * h)
    return J


def test_the_force_map_pushes_only_spans_the_mpc_bounds_and_stands_at_zero():
    c = _ctrl()
    a = np.tile([1.0, -1.0, -1.0], 4)[None]
    assert c.forces(a)[0].tolist() == [[120.0, -120.0, 0.0]] * 4  # a_z = -1: the ground does not pull
    # a_z = 0: each foot carries a quarter of the URDF's weight, 12.458 kg * 9.81 / 4 = 30.553 N
    np.testing.assert_allclose(c.forces(np.zeros((1, 12)))[0, :, 2], [12.458 * 9.81 / 4] * 4, rtol=1e-9)
    assert c.forces(np.ones((1, 12)))[0, :, 2].tolist() == [200.0] * 4
    # linear on either side of zero: a_z = -0.5 gives half the support, a_z = 0.5 halfway to 200 N
    half = c.forces(np.tile([0.0, 0.0, -0.5], 4)[None])[0, 0, 2], c.forces(np.tile([0.0, 0.0, 0.5], 4)[None])[0, 0, 2]
    np.testing.assert_allclose(half, [12.458 * 9.81 / 8, (12.458 * 9.81 / 4 + 200.0) / 2], rtol=1e-9)
    assert _ctrl(support=50.0).forces(np.zeros((1, 12)))[0, :, 2].tolist() == [50.0] * 4


def test_the_torques_are_virtual_work_through_the_legs_jacobian():
    """τ_leg = -J_legᵀ f: the leg pushes the ground with -f (swing.stance_torques), checked
    against a finite-difference Jacobian of leg_fk at a crouched, asymmetric pose."""
    q = np.array([0.1, 0.8, -1.6, -0.05, 1.0, -1.9, 0.2, 0.7, -1.4, -0.15, 0.95, -1.7])
    c = _ctrl(scale=[50.0, 40.0, 180.0])
    rng = np.random.default_rng(0)
    a = rng.uniform(-1, 1, (1, 12))
    s = RobotState.zeros(1)
    s.q[:] = q
    c.process(a, s)
    f = c.forces(a)[0]
    want = np.concatenate([-_fd_jacobian(q)[leg].T @ f[leg] for leg in range(4)])
    assert np.allclose(c.output(s)[0], want, atol=1e-6)
    s.q[:] = q + 0.05  # the leg moved within the policy step: the Jacobian follows it
    assert np.allclose(c.output(s)[0], np.concatenate([-_fd_jacobian(q + 0.05)[leg].T @ f[leg] for leg in range(4)]),
                       atol=1e-6)


def test_a_vertical_push_at_the_standing_pose_by_hand():
    """Standing pose (0, 0.9, -1.8): the toe is right under the thigh joint, so a vertical
    ground force f_z = 100 N needs no thigh torque, the calf 100 · l2 · sin(0.9) = 15.67 N·m,
    and the hip roll -100 · (±l0) (the toe sits l0 outboard, left legs +)."""
    s = RobotState.zeros(1)
    s.q[:] = robot.DEFAULT_JOINT_POS
    c = _ctrl(support=100.0)
    c.process(np.zeros((1, 12)), s)
    tau = c.output(s)[0].reshape(4, 3)
    side = np.array([-1.0, 1.0, -1.0, 1.0])  # FR, FL, RR, RL
    assert np.allclose(tau[:, 0], -100.0 * side * robot.L0, atol=1e-9)
    assert np.allclose(tau[:, 1], 0.0, atol=1e-9)
    assert np.allclose(tau[:, 2], 100.0 * robot.L2 * np.sin(0.9), atol=1e-9)


@pytest.mark.parametrize("scale", [[0.0, 1.0, 1.0], [1.0, 2.0], [1.0, float("nan"), 1.0]])
def test_a_bad_force_scale_is_one_config_error_naming_the_key(scale):
    with pytest.raises(ConfigError, match="controller.members.foot_force.scale"):
        _ctrl(scale=scale)


@pytest.mark.parametrize("support", [0.0, 200.0, float("nan")])
def test_a_support_force_outside_the_push_range_is_one_config_error_naming_the_key(support):
    with pytest.raises(ConfigError, match=r"controller.members.foot_force.support=.*must lie in \(0, scale z = 200\)"):
        _ctrl(support=support)


def test_the_four_controller_mix_blends_two_torque_members_and_pd_by_softmax():
    """The stack's torque against the members run alone and blended by hand: position targets by
    the sigmoid of one logit, then softmax([l_torque, l_foot_force, 0]) over τ_direct, τ_ff, PD(q*)."""
    cfg = OmegaConf.load(CONF / "proposed_foot_force.yaml")
    layout = stack_layout(cfg)
    assert layout.action_dim == 4 * 12 + 1 + 2  # four members, one position logit, two torque logits
    assert layout.weight_names == ("joint_position", "ik", "torque", "foot_force", "pd")
    limit = np.full(12, 33.5)
    stack = ControllerStack(cfg, 1, 0.0025, tau_limits=limit)
    assert stack.torque_group.names == ["torque", "foot_force", "pd"]
    rng = np.random.default_rng(3)
    a_jp, a_ik, a_t, a_ff = (rng.uniform(-0.3, 0.3, (1, 12)) for _ in range(4))
    l_pos, l_t, l_ff = 0.4, -0.7, 0.9
    s = RobotState.zeros(1)
    s.q[:] = robot.DEFAULT_JOINT_POS + rng.uniform(-0.1, 0.1, 12)
    s.dq[:] = rng.uniform(-1, 1, 12)
    stack.process(np.concatenate([a_jp, a_ik, a_t, a_ff, [[l_pos, l_t, l_ff]]], axis=1), s)
    # each member alone
    jp, ik = stack.members["joint_position"], stack.members["ik"]
    q_star = (1 / (1 + np.exp(-l_pos))) * jp.output(s) + (1 - 1 / (1 + np.exp(-l_pos))) * ik.output(s)
    pd = cfg.pd.kp * (q_star - s.q) - cfg.pd.kd * s.dq
    ff = _ctrl()
    ff.process(a_ff, s)
    w = np.exp([l_t, l_ff, 0.0]) / np.exp([l_t, l_ff, 0.0]).sum()
    want = np.clip(w[0] * a_t * limit + w[1] * ff.output(s) + w[2] * pd, -limit, limit)
    np.testing.assert_allclose(stack.torque(s), want, atol=1e-9)
    got = stack.weights()
    np.testing.assert_allclose([got["torque"][0], got["foot_force"][0], got["pd"][0]], w, atol=1e-12)
    # the foot-force member matters: without it (its weight given to the others) the torque differs
    assert np.abs(ff.output(s)).max() > 1.0
