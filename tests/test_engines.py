"""The two engines agree where the physics must agree (mass matrix, standing, a drop,
open-loop torques), and MuJoCo is deterministic, in one process and in the pool.

Oracles: PyBullet's own calculateMassMatrix and its trajectory, the robot's weight from the
URDF (12.458 kg × 9.81 m/s²)."""

from __future__ import annotations

import numpy as np
import pytest

from a1_softmix import robot
from a1_softmix.rotations import yaw_quat
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.state import RobotState
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import ENGINES, SimConfig, make_world
from tests.conftest import make_spec

WEIGHT_N = 12.458 * robot.GRAVITY
DT = SimConfig().dt


def _world(engine: str, n: int = 1, actuator: ActuatorConfig | None = None, **terrain):
    return make_world(np.arange(n), n, SimConfig(engine=engine), TerrainConfig(**terrain),
                      Actuator(actuator or ActuatorConfig()))


def _place(w, z: float, q=robot.DEFAULT_JOINT_POS, quat=None):
    n = w.n
    pos = np.c_[w.spawn, np.full(n, z)]
    w.reset_robots(np.arange(n), pos, np.tile(quat if quat is not None else [0, 0, 0, 1.0], (n, 1)),
                   np.tile(q, (n, 1)))


def _stand(w, steps: int, act: Actuator | None = None):
    """PD (kp 55, kd 2) to the standing pose through the a1_motor curve for ``steps`` substeps."""
    act = act or Actuator(ActuatorConfig())
    q, dq = np.zeros((w.n, 12)), np.zeros((w.n, 12))
    for _ in range(steps):
        w.read_joints(q, dq)
        tau = np.clip(55.0 * (robot.DEFAULT_JOINT_POS - q) - 2.0 * dq, -act.effort_limit, act.effort_limit)
        w.apply_torques(act.apply(tau, dq))
        w.step()


def _base(w) -> RobotState:
    st = RobotState.zeros(w.n)
    w.read_base(st, slice(0, w.n))
    return st


def test_the_engines_share_the_joint_space_mass_matrix_at_a_random_pose():
    rng = np.random.default_rng(7)
    q = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER)
    quat = np.array([0.1, 0.2, -0.3, 0.9]) / np.linalg.norm([0.1, 0.2, -0.3, 0.9])
    mats, bases = {}, {}
    for engine in ENGINES:
        w = _world(engine)
        _place(w, 1.0, q, quat)
        mats[engine], bases[engine] = w.mass_matrix(0), _base(w)
        w.close()
    np.testing.assert_allclose(mats["mujoco"], mats["pybullet"], atol=1e-9)
    # and both report the base where they were told to put it: COM and principal axes
    for b in bases.values():
        np.testing.assert_allclose(b.base_pos[0], [0.0, 0.0, 1.0], atol=1e-12)
        np.testing.assert_allclose(b.base_quat[0], quat, atol=1e-12)


@pytest.mark.parametrize("uneven", [False, True])
def test_a_robot_standing_2_s_under_pd_is_as_high_in_both_engines_and_its_toes_carry_its_weight(uneven):
    z0 = robot.STANDING_HEIGHT + (0.07 if uneven else 0.0)
    heights = {}
    for engine in ENGINES:
        w = _world(engine, uneven=uneven, margin=1.0)
        _place(w, z0)
        _stand(w, int(round(2.0 / DT)))
        heights[engine] = _base(w).base_pos[0, 2]
        force, trunk = np.zeros((1, 4, 3)), np.zeros(1, bool)
        w.read_contacts(force, trunk)
        assert not trunk.any()
        assert force[0, :, 2].sum() == pytest.approx(WEIGHT_N, rel=0.01), engine
        w.close()
    assert abs(heights["mujoco"] - heights["pybullet"]) < 0.01


def test_a_robot_dropped_from_half_a_metre_comes_to_rest_at_the_same_height():
    rest = {}
    for engine in ENGINES:
        w = _world(engine)
        _place(w, 0.5)
        _stand(w, int(round(2.0 / DT)))
        b = _base(w)
        assert np.abs(b.base_lin_vel[0]).max() < 0.01  # at rest
        rest[engine] = b.base_pos[0, 2]
        w.close()
    assert abs(rest["mujoco"] - rest["pybullet"]) < 0.01


def test_the_same_open_loop_torques_from_the_same_state_move_the_trunk_alike_for_50_ms():
    rng = np.random.default_rng(3)
    torques = rng.uniform(-10.0, 10.0, (int(round(0.05 / DT)), 12))
    ends = {}
    for engine in ENGINES:
        w = _world(engine)
        _place(w, 0.6)  # in the air: the contact models play no part
        for tau in torques:
            w.apply_torques(tau[None])
            w.step()
        ends[engine] = _base(w).base_pos[0]
        assert np.linalg.norm(ends[engine] - [0.0, 0.0, 0.6]) > 0.005  # it did move
        w.close()
    assert np.linalg.norm(ends["mujoco"] - ends["pybullet"]) < 0.001


@pytest.mark.parametrize("engine", ENGINES)
def test_a_robot_on_its_back_touches_the_ground_with_its_trunk_and_rests_on_it(engine):
    """Every link meets the ground (MuJoCo: one contact pair per robot geom), not only the toes."""
    w = _world(engine)
    _place(w, 0.3, quat=[1.0, 0.0, 0.0, 0.0])  # upside down
    _stand(w, int(round(1.0 / DT)))
    force, trunk = np.zeros((1, 4, 3)), np.zeros(1, bool)
    w.read_contacts(force, trunk)
    assert trunk.all()
    assert _base(w).base_pos[0, 2] < 0.1  # lies on its back, trunk box half-height 0.057 m
    w.close()


def test_mujoco_without_back_emf_integrates_with_euler_as_the_implicit_integrator_would():
    """Without the motor's damping MuJoCo steps with Euler (cheaper); implicitfast, which the
    back-EMF needs, follows the same trajectory through a drop and a swinging gait."""
    import mujoco

    worlds = [_world("mujoco", 2), _world("mujoco", 2)]
    assert worlds[0].model.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER
    worlds[1].model.opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    q, dq = np.zeros((2, 2, 12)), np.zeros((2, 2, 12))
    for w in worlds:
        _place(w, 0.45)
    worst = 0.0
    for t in range(int(round(1.0 / DT))):
        target = robot.DEFAULT_JOINT_POS + 0.3 * np.sin(4 * np.pi * t * DT + np.arange(12))
        for k, w in enumerate(worlds):
            w.read_joints(q[k], dq[k])
            w.apply_torques(np.clip(55.0 * (target - q[k]) - 2.0 * dq[k], -33.5, 33.5))
            w.step()
        worst = max(worst, float(np.abs(q[0] - q[1]).max()))
    assert worst < 1e-5  # rad (measured 3e-7)
    assert np.abs(_base(worlds[0]).base_pos[:, 2] - 0.45).max() > 0.1  # it did fall and land
    assert _world("mujoco", 1, ActuatorConfig(name="a1_dc_motor", braking=True, curve_speed="end")
                  ).model.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def _zero_gravity(w) -> None:
    if w.engine == "mujoco":
        w.model.opt.gravity[:] = 0.0
    else:
        from a1_softmix.sim.pybullet_engine.bullet import pb

        pb.setGravity(0, 0, 0, physicsClientId=w.client)


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("joint, torque", [(2, 5.0), (0, 30.0)])
def test_rotor_inertia_shows_in_a_joints_acceleration_under_a_known_torque(engine, joint, torque):
    """At rest in zero gravity, one step of torque τ on a calf (or 30 N·m on a hip, above the
    URDF's 20 N·m effort, which no engine may cap: the actuator model is the one limit):
    Δω = dt (M⁻¹ τ)_joint, M the plain URDF's full mass matrix with the armature on the leg
    diagonal (I_link + I_rotor)."""
    calf, tau = joint, np.zeros((1, 12))
    tau[0, calf] = torque
    plain = _world(engine)
    _place(plain, 1.0)
    m_plain = plain.mass_matrix(0, full=True)
    plain.close()
    for armature in (0.0, 0.01):
        m = m_plain.copy()
        m[6:, 6:] += armature * np.eye(12)
        expected = DT * np.linalg.solve(m, np.r_[np.zeros(6), tau[0]])[6 + calf]
        w = _world(engine, actuator=ActuatorConfig(armature=armature))
        _zero_gravity(w)
        _place(w, 1.0)
        w.apply_torques(tau)
        w.step()
        q, dq = np.zeros((1, 12)), np.zeros((1, 12))
        w.read_joints(q, dq)
        w.close()
        # MuJoCo's armature is exact; PyBullet's geared rotor links go through its iterative
        # constraint solver (20 iterations), as close as rotors.py's own test holds them
        rel = 1e-6 if engine == "mujoco" or armature == 0 else 0.05
        assert dq[0, calf] == pytest.approx(expected, rel=rel), armature


def _rollout(spec, workers: int, steps: int = 12) -> np.ndarray:
    from a1_softmix.envs.pool import RobotPool

    pool = RobotPool(spec, workers)
    try:
        rng = np.random.default_rng(0)
        pool.reset()
        obs = []
        for _ in range(steps):
            pool.buffers["action"][:] = rng.uniform(-1, 1, pool.buffers["action"].shape)
            pool.step()
            obs.append(pool.buffers["obs"].copy())
        return np.array(obs)
    finally:
        pool.close()


def test_mujoco_is_deterministic_and_its_pool_is_the_single_process():
    spec = make_spec("env.sim.engine=mujoco", "env.sim.robots_per_world=2", num_envs=4, seed=3)
    a = _rollout(spec, 0)
    np.testing.assert_array_equal(a, _rollout(spec, 0))
    np.testing.assert_array_equal(a, _rollout(spec, 2))
    # and a robot's physics does not depend on who shares its world
    b = _rollout(make_spec("env.sim.engine=mujoco", "env.sim.robots_per_world=4", num_envs=4, seed=3), 0)
    np.testing.assert_array_equal(a, b)


def test_an_unknown_engine_fails_in_one_line_naming_the_allowed_ones():
    from a1_softmix.errors import ConfigError

    with pytest.raises(ConfigError, match=r"^env\.sim\.engine=bullet: allowed values are pybullet, mujoco$"):
        _world("bullet")


@pytest.mark.parametrize("engine", ENGINES)
def test_a_joint_held_at_the_speed_clamp_moves_at_the_clamped_speed(engine):
    """actuator=urdf: 55 N·m hard caps and PyBullet's clamp at 28.6 rad/s. A calf driven at
    full torque in zero gravity reaches the clamp within a few steps; from then on it turns
    28.6 rad/s × dt per step (Bullet clamps before it integrates the positions, and MuJoCo's
    emulation must do the same)."""
    act = ActuatorConfig(name="urdf", effort_limit=[20.0, 55.0, 55.0], velocity_limit=[52.4, 28.6, 28.6],
                         saturation_effort=None)
    w = _world(engine, actuator=act)
    _zero_gravity(w)
    q0 = robot.DEFAULT_JOINT_POS.copy()
    q0[2] = -2.69  # the calf at its lower limit
    _place(w, 1.0, q0)
    tau = np.zeros((1, 12))
    tau[0, 2] = 55.0
    q, dq, angles = np.zeros((1, 12)), np.zeros((1, 12)), []
    for _ in range(14):
        w.apply_torques(tau)
        w.step()
        w.read_joints(q, dq)
        angles.append(q[0, 2])
    w.close()
    assert dq[0, 2] == pytest.approx(28.6, rel=1e-6)
    np.testing.assert_allclose(np.diff(angles[-4:]) / DT, 28.6, rtol=1e-3)


def test_mujoco_holds_a_batch_in_one_world_and_pybullet_in_worlds_of_robots_per_world():
    """MuJoCo steps each robot alone, so one world takes them all (fewer, larger calls);
    PyBullet's robots share a solver, so they go in worlds of env.sim.robots_per_world."""
    from a1_softmix.sim.world import robots_per_world

    assert robots_per_world(SimConfig(engine="mujoco", robots_per_world=16), 128) == 128
    assert robots_per_world(SimConfig(engine="pybullet", robots_per_world=16), 128) == 16
