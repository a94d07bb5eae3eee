"""Actuator models: the DC-motor torque-speed curve, PyBullet's joint speed clamp, and the
policies and torques that exploited the old physics."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pybullet as pb
import pytest

from a1_softmix import robot
from a1_softmix.config import validate
from a1_softmix.errors import ConfigError
from a1_softmix.sanity import A1_JOINT_SPEED, COL
from a1_softmix.sim.actuator import Actuator, ActuatorConfig, torque_speed_bounds
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import SimConfig, World, make_world
from tests.conftest import make_cfg, make_spec, run_module, sanity_rollout

FIXTURE = Path(__file__).parent / "fixtures" / "dash_exploit_policy.pt"
# The physics before commit f5efd0c: ideal motors, PyBullet's friction cone, a 5 ms step.
OLD_PHYSICS = ("actuator=ideal", "env.sim.cone_friction=true", "env.sim.dt=0.005", "env.sim.decimation=4")
DT = SimConfig().dt  # [s]


def _actuator(name: str) -> Actuator:
    from omegaconf import OmegaConf

    return Actuator(OmegaConf.to_object(make_cfg("+task=velocity", f"actuator={name}").actuator))


def test_curve_gives_stall_torque_at_rest_half_at_half_speed_none_at_no_load_speed():
    sat, vmax, lim = 33.5, 21.0, 33.5
    w = np.array([0.0, 10.5, 21.0, -10.5, -21.0])
    lo, hi = torque_speed_bounds(w, sat, vmax, lim)
    # hi = clip(33.5 (1 - w/21), 0, 33.5); lo = clip(33.5 (-1 - w/21), -33.5, 0)
    np.testing.assert_allclose(hi, [33.5, 16.75, 0.0, 33.5, 33.5])
    np.testing.assert_allclose(lo, [-33.5, -33.5, -33.5, -16.75, 0.0])


def test_curve_keeps_braking_torque_beyond_no_load_speed_and_clips_to_the_effort_limit():
    lo, hi = torque_speed_bounds(np.array([0.0, 30.0, -30.0]), 40.0, 20.0, 33.5)
    np.testing.assert_allclose(hi, [33.5, 0.0, 33.5])  # 40 at rest, capped at 33.5
    np.testing.assert_allclose(lo, [-33.5, -33.5, 0.0])  # braking against +30 rad/s: full


def test_hard_cap_models_pass_the_stack_torque_through():
    tau = np.full((2, 12), 50.0)
    for name in ("urdf", "ideal"):
        assert _actuator(name).apply(tau, np.full((2, 12), 1e3)) is tau


def test_power_envelope_is_the_curve_torque_times_speed_on_the_motoring_side():
    act = _actuator("a1_motor")
    dq = np.tile([[0.0, 10.5, -10.5, 21.0, 30.0, -30.0]], (1, 2))
    np.testing.assert_allclose(act.power_envelope(dq)[0, :6], [0.0, 175.875, 175.875, 0.0, 0.0, 0.0])
    # hard caps (urdf: hip 20, thigh and calf 55 N·m) allow their cap at every speed
    np.testing.assert_allclose(_actuator("urdf").power_envelope(dq)[0, :3], [0.0, 55.0 * 10.5, 55.0 * 10.5])


def test_a1_motor_clips_each_commanded_torque_to_the_curve_at_its_joint_speed():
    act = _actuator("a1_motor")  # stall 33.5 N·m, no-load 21 rad/s on every joint

    def applied(tau, dq):
        return act.apply(np.full((1, 12), tau), np.full((1, 12), dq))[0]

    np.testing.assert_allclose(applied(33.5, 10.5), 16.75)    # half speed: half the stall torque
    np.testing.assert_allclose(applied(-33.5, -10.5), -16.75)  # the same, turning backward
    np.testing.assert_allclose(applied(33.5, 30.0), 0.0)      # past no-load speed: no forward torque
    np.testing.assert_allclose(applied(-33.5, 30.0), -33.5)   # braking against it: full
    np.testing.assert_allclose(applied(5.0, 10.5), 5.0)       # inside the curve: untouched


def test_a1_motor_peak_power_is_a_quarter_of_stall_torque_times_no_load_speed():
    np.testing.assert_allclose(_actuator("a1_motor").peak_power, 33.5 * 21.0 / 4)


def _hung_robot(act: Actuator, clamp: float | None = None) -> World:
    """One robot whose trunk is held 1 m up by a fixed constraint: legs swing free.
    clamp: PyBullet's joint speed clamp [rad/s] (default: the actuator's)."""
    if clamp is not None:
        act = copy.copy(act)
        act.joint_speed_clamp = clamp
    w = make_world(np.array([0]), 1, SimConfig(), TerrainConfig(), act)
    pb.resetBasePositionAndOrientation(w.bodies[0], [0, 0, 1.0], [0, 0, 0, 1], physicsClientId=w.client)
    pb.createConstraint(w.bodies[0], -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [0, 0, 1.0],
                        physicsClientId=w.client)
    w.reset_robots([0], [[0, 0, 1.0]], [[0, 0, 0, 1]], robot.DEFAULT_JOINT_POS[None])
    return w


def _drive(act: Actuator, torque_of, steps: int, clamp: float | None = None) -> np.ndarray:
    """(steps, 12) joint speeds of a hung robot under torque_of(dq) through the actuator."""
    w = _hung_robot(act, clamp)
    q, dq = np.zeros((1, 12)), np.zeros((1, 12))
    out = []
    try:
        for _ in range(steps):
            tau = act.apply(np.clip(torque_of(dq), -act.effort_limit, act.effort_limit), dq)
            w.apply_torques(tau)
            w.step()
            w.read_joints(q, dq)
            out.append(dq[0].copy())
    finally:
        w.close()
    return np.array(out)


def test_free_thigh_at_full_torque_approaches_and_never_exceeds_its_no_load_speed():
    act = _actuator("a1_motor")
    thigh = 1  # FR thigh: 0.9 -> 4.19 rad of travel before its limit
    full = np.zeros((1, 12))
    full[0, thigh] = 1e3  # clipped to the effort limit
    speed = _drive(act, lambda dq: full, steps=int(round(0.12 / DT)))[:, thigh]  # 0.12 s
    assert speed.max() <= 21.0 * (1 + 1e-6)
    assert speed.max() >= 0.9 * 21.0  # the curve's time constant is ~20 ms here


def test_the_curve_alone_holds_a_free_thigh_near_its_no_load_speed():
    """As above with PyBullet's clamp at the ideal model's 100 rad/s: only the curve limits it
    (applied at each substep's start speed, so it may step a little past 21 rad/s)."""
    act = _actuator("a1_motor")
    full = np.zeros((1, 12))
    full[0, 1] = 1e3
    speed = _drive(act, lambda dq: full, steps=int(round(0.12 / DT)), clamp=100.0)[:, 1]
    assert 0.9 * 21.0 <= speed.max() <= 1.02 * 21.0, speed.max()
    ideal = _drive(_actuator("ideal"), lambda dq: full, steps=int(round(0.12 / DT)), clamp=100.0)[:, 1]
    assert ideal.max() > 1.5 * 21.0  # without the curve the same torque runs far past it


@pytest.mark.parametrize("name, passes", [("a1_motor", True), ("urdf", True), ("ideal", False)])
def test_pushing_each_joint_the_way_it_turns_cannot_pass_the_joint_speed_limit(name, passes):
    """An adversary: full torque in the direction each joint already turns, for 2 s."""
    act = _actuator(name)
    rng = np.random.default_rng(0)
    kick = rng.choice([-1.0, 1.0], size=(1, 12))

    def along(dq):
        return np.where(np.abs(dq) > 1e-3, np.sign(dq), kick) * act.effort_limit

    fastest = np.abs(_drive(act, along, steps=int(round(2.0 / DT)))).max(axis=0)
    within = bool((fastest <= act.velocity_limit * (1 + 1e-6)).all())
    real = bool((fastest <= 1.01 * A1_JOINT_SPEED).all())  # what a real A1 could do
    assert (within and (real or name == "urdf")) == passes, fastest
    if not passes:
        assert fastest.max() > 2 * A1_JOINT_SPEED  # the old physics: far past any real motor


def _run(*overrides: str, seconds: float = 5.0) -> tuple[float, float, float]:
    """One robot under the fixture until its first fall (or the end): world-frame speed [m/s]
    over that episode, its length [s] and its fastest joint [rad/s]."""
    trace, valid = sanity_rollout(FIXTURE, *overrides, seconds=seconds)
    first = trace[valid[:, 0], 0]  # the first episode, however short
    xy = first[:, [COL["x"], COL["y"]]]
    duration = len(xy) * 0.02
    return float(np.linalg.norm(xy[-1] - xy[0]) / duration), duration, float(first[:, COL["joint_speed"]].max())


def test_the_old_10_m_s_dash_policy_falls_within_a_second_under_the_default_motors_its_joints_at_21_rad_s():
    """The exploit needs joints far past 21 rad/s; under the A1 motor curve and PyBullet's clamp
    it gets none and falls (0.38 s here) without covering ground fast."""
    speed, duration, fastest = _run()
    assert duration < 1.0 and speed <= 4.0, (duration, speed)
    assert fastest <= 21.0 * 1.001, fastest


def test_the_old_10_m_s_dash_policy_still_runs_away_under_the_physics_it_was_trained_on():
    speed, duration, fastest = _run(*OLD_PHYSICS)
    assert duration == pytest.approx(5.0) and speed > 8.0  # the fixture is the exploit it stands for
    assert fastest > 4 * 21.0, fastest                      # on joints no A1 motor turns


def test_default_actuator_is_the_a1_motor_and_the_torque_action_spans_its_limits():
    from a1_softmix.control.stack import ControllerStack

    spec = make_spec(num_envs=1)
    assert spec.actuator.name == "a1_motor"
    act = Actuator(spec.actuator)
    stack = ControllerStack(spec.controller, 1, DT, tau_limits=act.effort_limit)
    full = np.zeros((1, stack.action_dim))
    full[:, stack.action_layout()["torque"]] = 1.0
    stack.process(full, None)
    np.testing.assert_allclose(stack.members["torque"].output(None), np.full((1, 12), 33.5))


@pytest.mark.parametrize("override, key", [
    ("actuator.velocity_limit=[0.0,21.0,21.0]", "actuator.velocity_limit"),
    ("actuator.effort_limit=[33.5,nan,33.5]", "actuator.effort_limit"),
    ("actuator.saturation_effort=[-1.0,33.5,33.5]", "actuator.saturation_effort"),
    ("actuator.effort_limit=[33.5,33.5]", "actuator.effort_limit"),
])
def test_non_positive_or_non_finite_limits_fail_naming_the_key(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        validate(make_cfg("+task=velocity", override))


def test_unknown_actuator_fails_in_one_line_naming_the_choices(tmp_path):
    r = run_module("a1_softmix.train", "+task=velocity", "actuator=stepper", cwd=tmp_path, timeout=60)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert lines == ["error: actuator=stepper: unknown actuator; allowed: a1_dc_motor, a1_motor, ideal, urdf"]


def test_geared_rotor_links_add_the_armature_to_a_joints_effective_inertia():
    """Oracle: PyBullet's own mass matrix, 1/((M + armature I)⁻¹)_jj (tests/rotor_oracle.py)."""
    from a1_softmix.sim.pybullet_engine import rotors
    from a1_softmix.sim.pybullet_engine.bullet import pybullet_data
    from tests import rotor_oracle as R

    plain = f"{pybullet_data.getDataPath()}/{robot.URDF}"
    for joint in ("FR_upper_joint", "FR_lower_joint"):
        without, with_armature = R.oracle_inertia(joint, 0.01)
        assert R.effective_inertia(plain, None, joint) == pytest.approx(without, rel=0.03)
        assert R.effective_inertia(rotors.rotor_urdf(0.01), rotors.GEAR, joint) == pytest.approx(with_armature, rel=0.05)


def test_armature_slows_a_free_calf_in_the_env_world_and_lifts_the_clamp_for_the_rotors():
    """Through World (as the env builds it): the same stall torque spins a hung calf up
    about three times slower with 0.01 kg·m² of armature (link 0.005, oracle 0.016), and
    the calf's rotor turns GEAR times as fast as the calf, unclamped."""
    from a1_softmix.sim.pybullet_engine import rotors

    calf, tau = 2, np.zeros((1, 12))
    tau[0, calf] = -5.0  # N·m, bending the knee; the plain calf stays under the 21 rad/s clamp
    speeds = {}
    for armature in (0.0, 0.01):
        act = Actuator(ActuatorConfig(armature=armature))
        w = make_world(np.array([0]), 1, SimConfig(), TerrainConfig(), act)
        try:
            pb.setGravity(0, 0, 0, physicsClientId=w.client)
            pb.createConstraint(w.bodies[0], -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [0, 0, 1.0],
                                physicsClientId=w.client)
            w.reset_robots([0], [[0, 0, 1.0]], [[0, 0, 0, 1]], robot.DEFAULT_JOINT_POS[None])
            q, dq = np.zeros((1, 12)), np.zeros((1, 12))
            for _ in range(4):  # 10 ms: far from the joint limit
                w.apply_torques(tau)
                w.step()
            w.read_joints(q, dq)
            speeds[armature] = dq[0, calf]
            if armature:
                names = {pb.getJointInfo(w.bodies[0], j, physicsClientId=w.client)[1].decode(): j
                         for j in range(pb.getNumJoints(w.bodies[0], physicsClientId=w.client))}
                rotor = pb.getJointState(w.bodies[0], names[f"{rotors.rotor_name(robot.JOINT_NAMES[calf])}_joint"],
                                         physicsClientId=w.client)[1]
                assert rotor == pytest.approx(rotors.GEAR * dq[0, calf], rel=0.01)
        finally:
            w.close()
    assert 2.5 < speeds[0.0] / speeds[0.01] < 3.5


def test_negative_or_non_finite_armature_fails_naming_the_key():
    for bad in (-0.01, float("nan")):
        with pytest.raises(ConfigError, match=r"actuator\.armature"):
            Actuator(ActuatorConfig(armature=bad))
