"""The A1's motors as physics (actuator=a1_dc_motor, sim/actuator.py): the curve with braking
past the no-load speed, the back-EMF held within each substep, the rotor inertia; in both
engines. Hand-computed: τ_sat = 33.5 N·m, ω_max = 21 rad/s, b = τ_sat/ω_max = 1.595 N·m·s/rad."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from a1_softmix import robot
from a1_softmix.sanity import COL
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import ENGINES, SimConfig, make_world
from tests.conftest import make_cfg, sanity_rollout

FIXTURES = Path(__file__).parent / "fixtures"


def _motor() -> Actuator:
    cfg = make_cfg("+task=dash", "actuator=a1_dc_motor").actuator
    return Actuator(cfg)


def test_the_dc_motor_option_is_the_a1_curve_with_rotors_braking_and_the_end_speed():
    m = _motor()
    s = m.summary()
    assert (s["effort_limit"], s["velocity_limit"], s["saturation_effort"]) == ([33.5] * 3, [21.0] * 3, [33.5] * 3)
    assert (s["armature"], s["braking"], s["curve_speed"], s["joint_speed_clamp"]) == (0.01, True, "end", 100.0)


def test_a_joint_driven_past_the_no_load_speed_gets_braking_torque():
    m = _motor()
    dq = np.full((1, 12), 30.0)  # an outside load spins every joint at 30 rad/s
    torque, damping = m.drive(np.full((1, 12), 33.5), dq)  # full forward command
    felt = m.applied(torque, damping, dq)
    np.testing.assert_allclose(felt, 33.5 * (1 - 30.0 / 21.0))  # -14.36 N·m: braking
    # the a1_motor option stops the same curve at 0
    old = Actuator(make_cfg("+task=dash").actuator)
    np.testing.assert_allclose(old.apply(np.full((1, 12), 33.5), dq), 0.0)


def test_on_the_curve_the_motor_is_stall_torque_plus_back_emf_damping_and_inside_it_the_command():
    m = _motor()
    dq = np.array([[10.0, -10.0, 0.0] * 4])
    cmd = np.array([[33.5, -33.5, 5.0] * 4])
    torque, damping = m.drive(cmd, dq)
    np.testing.assert_allclose(torque, [[33.5, -33.5, 5.0] * 4])
    np.testing.assert_allclose(damping, [[33.5 / 21.0, 33.5 / 21.0, 0.0] * 4])
    # felt at the end speed: on the curve, τ_sat (1 - ω/ω_max) = 17.55 N·m at 10 rad/s
    np.testing.assert_allclose(m.applied(torque, damping, dq)[0, :2], [33.5 * (1 - 10 / 21), -33.5 * (1 - 10 / 21)])
    # pushing against the motion (ω = -10, τ > 0) is on the effort cap, not the curve
    t2, d2 = m.drive(np.full((1, 12), 40.0), np.full((1, 12), -10.0))
    np.testing.assert_allclose(t2, 33.5)
    np.testing.assert_allclose(d2, 0.0)


def _spin_calf(engine: str, m: Actuator, seconds: float = 0.07):
    """A calf in zero gravity, the robot in the air, the other joints held by a PD as on a
    test rig, commanded +33.5 N·m: (its speed at each step's end (k,), the speed the engine
    took the damping at (k,)) [rad/s]."""
    w = make_world(np.array([0]), 1, SimConfig(engine=engine), TerrainConfig(), m)
    if engine == "mujoco":
        w.model.opt.gravity[:] = 0.0
    else:
        from a1_softmix.sim.pybullet_engine.bullet import pb

        pb.setGravity(0, 0, 0, physicsClientId=w.client)
    q0 = robot.DEFAULT_JOINT_POS.copy()
    q0[2] = -2.69  # the FR calf at its lower limit: 1.78 rad of range ahead
    w.reset_robots([0], [[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0, 1.0]], q0[None])
    q, dq = q0[None].copy(), np.zeros((1, 12))
    speeds, damped = [], []
    try:
        for _ in range(int(round(seconds / SimConfig().dt))):
            cmd = 55.0 * (q0 - q) - 2.0 * dq  # the other joints held by the PD, as on a test rig
            cmd[0, 2] = 33.5
            torque, damping = m.drive(cmd, dq)
            w.apply_torques(torque, damping)
            w.step()
            w.read_joints(q, dq)
            speeds.append(dq[0, 2])
            damped.append(w.damping_speeds(dq)[0, 2])
    finally:
        w.close()
    return np.array(speeds), np.array(damped)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_joint_at_full_command_speeds_up_along_the_curve_and_settles_at_the_no_load_speed(engine):
    """Commanded +33.5 N·m for 0.07 s, the calf's speed rises to 21 rad/s (time constant
    (I_link + I_rotor)/b ≈ 0.01 s) and never passes it."""
    speeds, _ = _spin_calf(engine, _motor())
    assert speeds.max() <= 21.0 * 1.002
    # PyBullet's geared rotor links go through its iterative solver (20 iterations), which
    # drags them a little: the calf settles 4-5% short there (MuJoCo's armature is exact)
    assert speeds[-1] > (0.97 if engine == "mujoco" else 0.95) * 21.0, speeds[::4]
    assert np.all(np.diff(speeds[:10]) > 0)  # it accelerates along the curve from standstill


def test_pybullet_takes_the_back_emf_at_the_speed_the_joint_ends_the_step_with():
    """Bullet applies the damping explicitly, at a predicted end speed (the last step's change
    of speed carried on): while the calf speeds up, the prediction is within a third of the
    error the start speed would make (the start speed misses by the whole step's Δω)."""
    speeds, damped = _spin_calf("pybullet", _motor(), seconds=0.03)
    start = np.concatenate([[0.0], speeds[:-1]])
    run = slice(2, None)  # from the third step: two speeds to extrapolate from
    err_pred = np.abs(damped - speeds)[run].sum()
    err_start = np.abs(start - speeds)[run].sum()
    assert err_start > 1.0  # rad/s summed: the calf really accelerates
    assert err_pred < err_start / 3, (err_pred, err_start)


@pytest.mark.parametrize("engine", ENGINES)
def test_a_short_dash_under_the_motor_physics_keeps_its_work_on_the_curve(engine):
    """The 10 m/s dash exploit policy (it falls, but works its motors hard), 2 s: at most 5%
    of the positive motor work beyond the curve (measured: MuJoCo 1.0%, PyBullet 3.7% with
    the damping at the predicted end speed, 11% at the start speed; a1_motor 22%), and no
    peak above the curve's 2110 W."""
    trace, valid = sanity_rollout(FIXTURES / "dash_exploit_policy.pt", "actuator=a1_dc_motor",
                                  f"env.sim.engine={engine}", seconds=2.0, robots=2)
    work = trace[..., COL["pos_work"]][valid].sum()
    off = trace[..., COL["off_curve_work"]][valid].sum()
    assert work > 100.0  # J: the motors did work
    assert off / work <= 0.05
    assert trace[..., COL["peak_power"]][valid].max() <= 1.01 * _motor().peak_power.sum()
