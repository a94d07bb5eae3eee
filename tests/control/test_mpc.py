"""Convex-MPC baseline: QP constraints, statics, swing curve, torque map, fallback."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from a1_softmix import kinematics, robot
from a1_softmix.control import base
from a1_softmix.control.mpc import swing
from a1_softmix.control.mpc.controller import MPCController
from a1_softmix.control.mpc.gait import TrotGait
from a1_softmix.control.mpc.model import body_model
from a1_softmix.control.mpc.qp import QPConfig, SparseMPC
from a1_softmix.sim.state import RobotState

N = 10
FEET = np.array(  # toes relative to the COM, standing [m]
    [[0.18, -0.13, -0.25], [0.18, 0.13, -0.25], [-0.19, -0.13, -0.25], [-0.19, 0.13, -0.25]]
)


def _config(**kw) -> QPConfig:
    model = body_model()
    p = MPCController.Params()
    args = dict(
        horizon=N, dt=p.mpc_dt, mass=model.mass, inertia=model.inertia,
        weights=np.array(p.weights), force_weight=p.force_weight, friction=p.friction,
        fz_min=p.fz_min, fz_max=p.fz_max, eps_abs=p.eps_abs, eps_rel=p.eps_rel,
        max_iter=p.max_iter, rho=p.osqp_rho, scaling=p.osqp_scaling,
        check_termination=p.osqp_check_termination,
    )
    args.update(kw)
    return QPConfig(**args)


def _solve(cfg: QPConfig, x0: np.ndarray, x_ref: np.ndarray, contact: np.ndarray):
    mpc = SparseMPC(1, cfg)
    r = np.broadcast_to(FEET, (1, N, 4, 3)).copy()
    data = mpc.build(x0[None], x_ref[None], r, contact[None])
    return mpc.solve_one(0, data)


def _standing_state(z: float = 0.24) -> np.ndarray:
    x0 = np.zeros(12)
    x0[5] = z
    return x0


def test_qp_solution_satisfies_friction_pyramid_and_force_bounds():
    cfg = _config()
    x0 = _standing_state()
    x0[9:12] = [0.8, -0.4, 0.3]  # far from the reference: forces work hard
    x0[0:2] = [0.1, -0.1]
    x_ref = np.repeat(_standing_state()[None], N, 0)
    x_ref[:, 9] = 1.5
    contact = np.tile([True, False, False, True], (N, 1))
    contact[5:] = ~contact[5:]
    plan, status = _solve(cfg, x0, x_ref, contact)
    assert plan is not None, status
    fx, fy, fz = plan[..., 0], plan[..., 1], plan[..., 2]
    tol = 1e-2 * cfg.mass * robot.GRAVITY  # OSQP's tolerance, in newtons
    assert np.all(np.abs(fx) <= cfg.friction * fz + tol)
    assert np.all(np.abs(fy) <= cfg.friction * fz + tol)
    assert np.all(fz[contact] >= cfg.fz_min - tol) and np.all(fz[contact] <= cfg.fz_max + tol)
    assert np.all(np.abs(plan[~contact]) <= tol)
    assert np.abs(fx[contact]).max() > 1.0  # the test is not vacuous


def test_standing_robot_forces_sum_to_weight():
    cfg = _config()
    x0 = _standing_state()
    plan, status = _solve(cfg, x0, np.repeat(x0[None], N, 0), np.ones((N, 4), bool))
    assert plan is not None, status
    weight = cfg.mass * robot.GRAVITY
    assert abs(plan[0, :, 2].sum() - weight) < 0.01 * weight
    assert np.abs(plan[0, :, :2]).max() < 0.01 * weight


def test_model_mass_is_the_urdf_total():
    assert body_model().mass == pytest.approx(12.458, abs=1e-6)


def test_swing_curve_meets_footholds_and_apex():
    start = np.array([[0.1, -0.1, 0.02], [0.3, 0.2, 0.05]])
    end = np.array([[0.3, -0.12, 0.02], [0.1, 0.1, 0.05]])
    apex = 0.08
    p0, v0 = swing.swing_curve(start, end, np.zeros(2), apex)
    p1, v1 = swing.swing_curve(start, end, np.ones(2), apex)
    pm, _ = swing.swing_curve(start, end, np.full(2, 0.5), apex)
    np.testing.assert_allclose(p0, start, atol=1e-12)
    np.testing.assert_allclose(p1, end, atol=1e-12)
    np.testing.assert_allclose(v0, 0.0, atol=1e-12)
    np.testing.assert_allclose(v1, 0.0, atol=1e-12)
    np.testing.assert_allclose(pm[:, 2], (start[:, 2] + end[:, 2]) / 2 + apex, atol=1e-12)
    s = np.linspace(0, 1, 201)
    z = swing.swing_curve(start[0], end[0], s, apex)[0][:, 2]
    assert np.argmax(z) == 100  # the apex is at mid-swing


def test_swing_curve_derivative_matches_finite_difference():
    start, end = np.array([0.1, -0.1, 0.02]), np.array([0.3, -0.12, 0.04])
    s, h = np.array(0.37), 1e-6
    _, v = swing.swing_curve(start, end, s, 0.08)
    fd = (swing.swing_curve(start, end, s + h, 0.08)[0] - swing.swing_curve(start, end, s - h, 0.08)[0]) / (2 * h)
    np.testing.assert_allclose(v, fd, atol=1e-6)


def test_stance_torques_match_virtual_work():
    rng = np.random.default_rng(0)
    q = robot.DEFAULT_JOINT_POS + rng.uniform(-0.3, 0.3, (5, 12))
    f = rng.normal(0, 30, (5, 4, 3))
    tau = swing.stance_torques(q, f)
    dq = rng.normal(0, 1e-6, (5, 12))
    dp = kinematics.leg_fk(q + dq) - kinematics.leg_fk(q)  # (5, 4, 3)
    # Work done by the motors equals the work the toe does against the ground force.
    np.testing.assert_allclose((tau * dq).sum(-1), -(f * dp).sum((-1, -2)), rtol=1e-4, atol=1e-9)


def test_trot_pairs_diagonal_legs_and_shortens_stance_with_speed():
    gait = TrotGait(2, swing_time=0.16, stance_max=0.3, stance_min=0.16, stance_slope=0.09)
    gait.set_speed(np.array([0.0, 1.6]))
    assert gait.stance[1] < gait.stance[0]
    for _ in range(200):
        gait.advance(0.005)
        c = gait.contact()
        assert np.array_equal(c[:, 0], c[:, 3]) and np.array_equal(c[:, 1], c[:, 2])
        assert np.all(c.sum(1) >= 2)


def _standing(n: int = 1) -> RobotState:
    state = RobotState.zeros(n)
    state.q[:] = robot.DEFAULT_JOINT_POS
    state.base_pos[:, 2] = robot.STANDING_HEIGHT
    state.command[:, 0] = 0.5
    state.foot_force[:, :, 2] = 30.0  # every toe on the ground
    return state


def test_controller_contract():
    assert base._REGISTRY["mpc"] is MPCController
    ctrl = MPCController(2, MPCController.Params(), 0.005)
    assert ctrl.action_dim == 0 and ctrl.kind == "torque" and ctrl.needs_base_state
    state = _standing(2)
    ctrl.reset(np.arange(2), state)
    ctrl.process(np.zeros((2, 0)), state)
    tau = ctrl.output(state)
    assert tau.shape == (2, 12) and np.all(np.isfinite(tau))
    assert ctrl.metrics() == {"mpc_qp_fallbacks": 0.0}


@pytest.mark.parametrize("case", ["infeasible", "nan_state"])
def test_failed_qp_takes_fallback_and_counts(case):
    ctrl = MPCController(1, MPCController.Params(), 0.005)
    if case == "infeasible":  # a negative friction pyramid, which the config refuses
        ctrl.qp = SparseMPC(1, dataclasses.replace(ctrl.qp_config, friction=-0.5), robot.GRAVITY)
    state = _standing()
    ctrl.reset(np.array([0]), state)
    if case == "nan_state":
        state.base_lin_vel[0, 0] = np.nan
    ctrl.process(np.zeros((1, 0)), state)
    tau = ctrl.output(state)
    assert ctrl.metrics()["mpc_qp_fallbacks"] == 1.0
    assert np.all(np.isfinite(ctrl.forces))
    # Safe stance: the weight shared equally among the stance feet, no tangential force.
    contact = ctrl.loaded[0]
    assert contact.all()  # _standing: every toe carries 30 N
    np.testing.assert_allclose(ctrl.forces[0, :, :2], 0.0)
    np.testing.assert_allclose(ctrl.forces[0, :, 2], ctrl.mass * robot.GRAVITY / 4)
    assert tau.shape == (1, 12)


def test_mpc_yaml_composes_every_param_with_its_default_into_a_working_stack():
    from omegaconf import OmegaConf

    from a1_softmix.control.stack import ControllerStack
    from tests.conftest import make_cfg

    cfg = make_cfg("+task=velocity", "controller=mpc").controller
    assert cfg.name == "mpc" and cfg.trainable is False and list(cfg.members) == ["mpc"]
    defaults = dataclasses.asdict(MPCController.Params())
    assert OmegaConf.to_container(cfg.members.mpc) == defaults
    stack = ControllerStack(cfg, num_envs=1, dt=0.005)
    assert stack.action_dim == 0 and stack.members["mpc"].params == MPCController.Params()


def test_mpc_yaml_takes_an_override_of_one_param_without_a_plus():
    from tests.conftest import make_cfg

    cfg = make_cfg("+task=velocity", "controller=mpc", "controller.members.mpc.swing_time=0.2")
    assert cfg.controller.members.mpc.swing_time == 0.2
    assert cfg.controller.members.mpc.stance_max == MPCController.Params().stance_max


def test_ground_plane_from_hand_made_foot_points():
    from a1_softmix.control.mpc import ground

    # Four contact points on z = 0.03 + 0.1 x - 0.2 y, plus a level set.
    xy = np.array([[0.2, -0.15], [0.2, 0.15], [-0.2, -0.15], [-0.2, 0.15]])
    z = 0.03 + 0.1 * xy[:, 0] - 0.2 * xy[:, 1]
    pts = np.stack([np.c_[xy, z], np.c_[xy, np.full(4, 0.05)]])  # (2, 4, 3)
    coef = ground.fit_plane(pts, slope_reg=0.0)
    np.testing.assert_allclose(coef, [[0.03, 0.1, -0.2], [0.05, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_allclose(ground.plane_height(coef, np.zeros((2, 1, 2)))[:, 0], [0.03, 0.05])
    # The ridge pulls the slopes towards level but keeps the mean height.
    reg = ground.fit_plane(pts, slope_reg=1.0)
    assert np.all(np.abs(reg[0, 1:]) < np.abs(coef[0, 1:]))
    np.testing.assert_allclose(ground.plane_height(reg, pts[:, None, :, :2].mean(2)).ravel(), pts[..., 2].mean(1))
    # Heading +x: uphill ahead (b > 0) is nose up, ground rising to the right is roll < 0.
    rp = ground.plane_roll_pitch(coef, np.zeros(2), max_angle=1.0)
    np.testing.assert_allclose(rp[0], [np.arctan(-0.2), -np.arctan(0.1)])
    # Turned to face +y, the same plane falls ahead (nose down) and to the left.
    rp90 = ground.plane_roll_pitch(coef, np.full(2, np.pi / 2), max_angle=1.0)
    np.testing.assert_allclose(rp90[0], [-np.arctan(0.1), np.arctan(0.2)], atol=1e-12)
    assert np.all(np.abs(ground.plane_roll_pitch(coef * 10, np.zeros(2), 0.25)) <= 0.25)


def test_stance_state_handles_early_and_late_touchdown():
    from a1_softmix.control.mpc import ground

    sched = np.array([[True, True, False, False]])
    measured = np.array([[False, True, True, True]])
    prog = np.array([[0.0, 0.0, 0.3, 0.8]])
    loaded = ground.stance_state(sched, np.zeros((1, 4), bool), measured, prog, early_after=0.5)
    # Late foot 0 waits for contact; foot 1 loads; foot 2's contact is too early in its
    # swing (a scuff); foot 3 touched down early and loads.
    assert loaded.tolist() == [[False, True, False, True]]
    # Once touched, a stance foot stays loaded through a brief loss of contact...
    again = ground.stance_state(sched, loaded, np.zeros((1, 4), bool), prog, 0.5)
    assert again.tolist() == [[False, True, False, True]]
    # ... and is released at its next swing's start.
    off = ground.stance_state(np.zeros((1, 4), bool), loaded, measured, np.zeros((1, 4)), 0.5)
    assert not off.any()


def test_airborne_robot_applies_no_stance_torque_and_estimates_ground_on_touchdown():
    ctrl = MPCController(1, MPCController.Params(), 0.005)
    state = _standing()
    state.foot_force[:] = 0.0  # dropped from the air: no toe touches
    ctrl.reset(np.array([0]), state)
    ctrl.process(np.zeros((1, 0)), state)
    ctrl.output(state)
    assert not ctrl.loaded.any()  # no foot pushes before it touches
    before = ctrl.ground_pts[0, :, 2].copy()
    state.base_pos[:, 2] += 0.04  # now on ground 4 cm higher, same pose... the toes tell
    state.foot_force[:, :, 2] = 30.0
    ctrl.output(state)
    np.testing.assert_allclose(ctrl.ground_pts[0, :, 2], before + 0.04, atol=1e-9)
    assert ctrl.loaded[0].all()  # landing: every foot is a stance foot


def test_robot_lands_on_all_feet_before_it_trots():
    params = MPCController.Params()
    ctrl = MPCController(1, params, 0.005)
    state = _standing()
    state.foot_force[:, 2:] = 0.0  # the hind toes have not touched yet
    ctrl.reset(np.array([0]), state)
    ctrl.process(np.zeros((1, 0)), state)
    for _ in range(10):
        ctrl.output(state)
    assert ctrl.landing[0] and ctrl.gait.phase[0] == 0.0  # gait frozen, standing
    state.foot_force[:, :, 2] = 30.0
    steps = int(np.ceil(params.land_settle / 0.005))
    for _ in range(steps - 1):
        ctrl.output(state)
    assert ctrl.landing[0]
    ctrl.output(state)
    ctrl.output(state)
    assert not ctrl.landing[0] and ctrl.gait.phase[0] > 0.0


def test_caught_toe_lifts_while_the_robot_stands():
    ctrl = MPCController(1, MPCController.Params(), 0.005)
    state = _standing()
    ctrl.reset(np.array([0]), state)
    ctrl.landing[:] = False  # trotting
    state.foot_force[0, 1, 2] = -200.0  # the terrain pulls toe FL down
    ctrl.process(np.zeros((1, 0)), state)
    tau = ctrl.output(state)
    assert ctrl.caught[0].tolist() == [False, True, False, False] and ctrl.landing[0]
    assert not ctrl.loaded[0, 1] and ctrl.loaded[0, [0, 2, 3]].all()
    # FL's joint PD pulls the toe up: the torques lift it (J dq points up in z).
    J = kinematics.leg_jacobian(state.q)[0, 1]
    assert (J @ np.linalg.solve(np.diag(ctrl.kp[3:6]), tau[0, 3:6]))[2] > 0
    state.foot_force[0, 1, 2] = 30.0  # free again: it lands, then the trot resumes
    ctrl.output(state)
    assert not ctrl.caught[0].any() and ctrl.loaded[0].all() and ctrl.landing[0]


def test_limit_drop_caps_how_far_below_the_toe_a_target_goes():
    toe = np.array([[0.1, 0.2, 0.10], [0.0, 0.0, 0.05]])
    target = np.array([[0.3, 0.2, 0.00], [0.1, 0.0, 0.20]])
    out = swing.limit_drop(target, toe, 0.03)
    np.testing.assert_allclose(out, [[0.3, 0.2, 0.07], [0.1, 0.0, 0.20]])


def test_solve_times_ring_buffer():
    from a1_softmix.control.mpc.controller import SOLVE_TIMES_LEN

    ctrl = MPCController(2, MPCController.Params(), 0.005)
    state = _standing(2)
    ctrl.reset(np.arange(2), state)
    ctrl.process(np.zeros((2, 0)), state)
    for _ in range(4):  # solve_period 0.01 s at dt 0.005: two MPC steps
        ctrl.output(state)
    assert isinstance(ctrl.solve_times, np.ndarray) and ctrl.solve_times.shape == (SOLVE_TIMES_LEN,)
    t = ctrl.solve_times_valid()
    assert t.shape == (4,) and np.all((t > 0) & (t < 1.0))
    assert np.isnan(ctrl.solve_times[4:]).all()


def test_preallocated_build_matches_fresh_arrays():
    cfg = _config()
    rng = np.random.default_rng(1)
    mpc = SparseMPC(2, cfg)
    x0 = rng.normal(0, 0.2, (2, 12))
    x_ref = rng.normal(0, 0.2, (2, N, 12))
    r = FEET + rng.normal(0, 0.02, (2, N, 4, 3))
    contact = rng.random((2, N, 4)) < 0.6
    for _ in range(2):  # the second build reuses the buffers
        buffered = {k: v.copy() for k, v in mpc.build(x0, x_ref, r, contact).items()}
    mpc.n = -1  # any other batch size takes the fresh-array path
    fresh = mpc.build(x0, x_ref, r, contact)
    for k in fresh:
        np.testing.assert_array_equal(buffered[k], fresh[k])
