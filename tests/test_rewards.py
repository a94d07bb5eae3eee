"""Reward terms, the paper's two tasks (conf/task/*.yaml), commands and terminations."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from a1_softmix.errors import ConfigError
from a1_softmix.tasks import rewards
from a1_softmix.tasks.rewards import RewardInputs
from a1_softmix.tasks.task import Task, TaskConfig

CONF = Path(__file__).resolve().parent.parent / "conf" / "task"


def _task(name: str, **overrides) -> Task:
    d = OmegaConf.to_container(OmegaConf.load(CONF / f"{name}.yaml"), resolve=True)
    d.update(overrides)
    return Task(TaskConfig(**d))


def _x(lin=(0.0, 0.0, 0.0), ang=(0.0, 0.0, 0.0), cmd=(0.0, 0.0, 0.0), tau_sq=0.0) -> RewardInputs:
    return RewardInputs(
        lin_vel_b=np.atleast_2d(np.asarray(lin, dtype=float)),
        ang_vel_b=np.atleast_2d(np.asarray(ang, dtype=float)),
        command=np.atleast_2d(np.asarray(cmd, dtype=float)),
        tau_sq=np.atleast_1d(np.asarray(tau_sq, dtype=float)),
    )


# --- terms --------------------------------------------------------------------------
def test_track_lin_vel_xy_exp_by_hand():
    # vx = 1.0, vx* = 0.5 -> exp(-0.25 / 0.4)
    x = _x(lin=(1.0, 0.0, 0.3), cmd=(0.5, 0.0, 0.0))
    np.testing.assert_allclose(rewards.track_lin_vel_xy_exp(x, sigma_sq=0.4), [np.exp(-0.25 / 0.4)], rtol=1e-12)
    # both components: (0.2-0.5)^2 + (0.1+0.3)^2 = 0.09 + 0.16 = 0.25; vz ignored
    x = _x(lin=(0.2, 0.1, 5.0), cmd=(0.5, -0.3, 9.0))
    np.testing.assert_allclose(rewards.track_lin_vel_xy_exp(x, sigma_sq=0.4), [np.exp(-0.625)], rtol=1e-12)
    np.testing.assert_allclose(rewards.track_lin_vel_xy_exp(x, sigma_sq=0.25), [np.exp(-1.0)], rtol=1e-12)
    assert rewards.track_lin_vel_xy_exp(_x(lin=(0.7, -0.2, 0), cmd=(0.7, -0.2, 0)), 0.4)[0] == 1.0


def test_track_ang_vel_z_exp_by_hand():
    # wz = 0.1, wz* = -0.3 -> exp(-0.16 / 0.4) = exp(-0.4); wx, wy ignored
    x = _x(ang=(2.0, -3.0, 0.1), cmd=(1.0, 1.0, -0.3))
    np.testing.assert_allclose(rewards.track_ang_vel_z_exp(x, sigma_sq=0.4), [np.exp(-0.4)], rtol=1e-12)


def test_lin_vel_z_sq_by_hand():
    np.testing.assert_allclose(rewards.lin_vel_z_sq(_x(lin=(3.0, 2.0, -0.5))), [0.25])


def test_ang_vel_z_sq_by_hand():
    np.testing.assert_allclose(rewards.ang_vel_z_sq(_x(ang=(3.0, 2.0, -0.7))), [0.49])


def test_forward_vel_pos_keeps_only_forward_speed():
    x = RewardInputs(np.array([[1.3, 5.0, 1.0], [-0.8, 0.0, 0.0], [0.0, 0.0, 0.0]]), np.zeros((3, 3)),
                     np.zeros((3, 3)), np.zeros(3))
    np.testing.assert_array_equal(rewards.forward_vel_pos(x), [1.3, 0.0, 0.0])


def test_torque_sq_passes_the_sum_of_squares_through():
    np.testing.assert_array_equal(rewards.torque_sq(_x(tau_sq=[1234.5])), [1234.5])


def test_terms_are_vectorised_over_robots():
    x = RewardInputs(np.array([[1.0, 0, 0], [0.5, 0, 0]]), np.zeros((2, 3)), np.array([[0.5, 0, 0]] * 2), np.zeros(2))
    np.testing.assert_allclose(rewards.track_lin_vel_xy_exp(x, 0.4), [np.exp(-0.625), 1.0], rtol=1e-12)


# --- the velocity task ----------------------------------------------------------------
def test_velocity_task_gives_the_papers_reward():
    task = _task("velocity")
    # vx=1.0, vy=0.1, vz=-0.2, wz=0.3; command (0.5, -0.1, 0.1); Σ τ² = 400
    x = _x(lin=(1.0, 0.1, -0.2), ang=(0.5, -0.5, 0.3), cmd=(0.5, -0.1, 0.1), tau_sq=400.0)
    expected = (
        2.0 * np.exp(-(0.25 + 0.04) / 0.4)  # α_xy exp(-((vx-vx*)² + (vy-vy*)²)/0.4)
        + 1.0 * np.exp(-0.04 / 0.4)  # α_ω exp(-(wz-wz*)²/0.4)
        - 0.02 * 0.04  # α_z vz²
        - 2.5e-5 * 400.0  # α_τ Σ τ²
    )
    r, parts = task.reward(x)
    np.testing.assert_allclose(r, [expected], rtol=1e-12)
    assert parts.shape == (1, 4)
    np.testing.assert_allclose(parts.sum(axis=1), r, rtol=1e-12)
    np.testing.assert_allclose(
        parts[0], [2.0 * np.exp(-0.725), np.exp(-0.1), -0.0008, -0.01], rtol=1e-12
    )


def test_velocity_task_is_not_clipped_at_zero():
    task = _task("velocity")
    # far off the command and large torques: 2 exp(-(100+0)/0.4) + exp(-4/0.4) - 0.02 - 2.5e-5 * 1e6
    x = _x(lin=(-9.5, -0.5, 1.0), ang=(0, 0, 2.0), cmd=(0.5, -0.5, 0.0), tau_sq=1e6)
    r, _ = task.reward(x)
    expected = 2 * np.exp(-250.0) + np.exp(-10.0) - 0.02 - 25.0
    np.testing.assert_allclose(r, [expected], rtol=1e-12)
    assert r[0] < 0


def test_perfect_tracking_scores_three_per_step():
    task = _task("velocity")
    r, _ = task.reward(_x(lin=(0.8, 0.2, 0.0), ang=(0.0, 0.0, -0.4), cmd=(0.8, 0.2, -0.4)))
    np.testing.assert_allclose(r, [3.0], rtol=1e-15)


# --- the dash task --------------------------------------------------------------------
def test_dash_task_gives_the_papers_reward():
    task = _task("dash")
    # r' = 2 max(0, 1.5) - 1 (0.4)² - 0.02 (0.3)² - 2.5e-5 · 2000 = 3 - 0.16 - 0.0018 - 0.05
    x = _x(lin=(1.5, 0.7, 0.3), ang=(1.0, 1.0, 0.4), tau_sq=2000.0)
    r, _ = task.reward(x)
    np.testing.assert_allclose(r, [3.0 - 0.16 - 0.0018 - 0.05], rtol=1e-12)


def test_dash_task_clips_negative_reward_to_zero():
    task = _task("dash")
    # backwards: r' = 2·0 - 1·(1.0)² - 0.02·0 - 2.5e-5·1000 = -1.025 -> 0
    r, parts = task.reward(_x(lin=(-1.0, 0.0, 0.0), ang=(0.0, 0.0, 1.0), tau_sq=1000.0))
    np.testing.assert_allclose(parts.sum(axis=1), [-1.025], rtol=1e-12)
    np.testing.assert_array_equal(r, [0.0])


def test_dash_commands_are_zero():
    task = _task("dash")
    rng = np.random.default_rng(0)
    cmds = np.array([task.sample_command(rng) for _ in range(100)])
    np.testing.assert_array_equal(cmds, 0.0)


# --- commands -------------------------------------------------------------------------
def test_velocity_commands_lie_in_and_cover_the_papers_ranges():
    task = _task("velocity")
    rng = np.random.default_rng(1)
    cmds = np.array([task.sample_command(rng) for _ in range(2000)])
    assert cmds.shape == (2000, 3)
    lo, hi = np.array([0.3, -0.5, -0.5]), np.array([1.6, 0.5, 0.5])
    assert np.all(cmds >= lo) and np.all(cmds <= hi)
    # U(lo, hi) with 2000 draws: min/max within ~1% of the range of the bounds
    np.testing.assert_allclose(cmds.min(axis=0), lo, atol=0.01 * (hi - lo).max())
    np.testing.assert_allclose(cmds.max(axis=0), hi, atol=0.01 * (hi - lo).max())
    np.testing.assert_allclose(cmds.mean(axis=0), (lo + hi) / 2, atol=0.03)


def test_a_command_is_one_uniform_draw_per_axis_from_the_robots_stream():
    task = _task("velocity")
    expected = np.random.default_rng(7).uniform([0.3, -0.5, -0.5], [1.6, 0.5, 0.5])
    np.testing.assert_array_equal(task.sample_command(np.random.default_rng(7)), expected)


def test_a_robots_commands_do_not_depend_on_which_rows_its_worker_holds():
    """Each robot draws from the stream (seed, global id), so a pool that splits the robots
    between workers gives every robot the commands one process gives it."""
    from a1_softmix.envs.batch import RobotBatch, allocate
    from tests.conftest import make_spec

    spec = make_spec(num_envs=4)
    whole, part = allocate(spec), allocate(spec)
    batches = [RobotBatch(spec, 0, 4, whole), RobotBatch(spec, 2, 4, part)]
    try:
        for b in batches:
            b.reset_all()
        np.testing.assert_array_equal(part["command"][2:4], whole["command"][2:4])
        assert not np.array_equal(whole["command"][0], whole["command"][2])  # streams differ by robot
    finally:
        for b in batches:
            b.close()


# --- config errors --------------------------------------------------------------------
def test_unknown_reward_term_raises_config_error():
    with pytest.raises(ConfigError) as e:
        Task(TaskConfig(rewards={"track_lin_vel": {"weight": 1.0}}))
    msg = str(e.value)
    assert "task.rewards.track_lin_vel" in msg and "track_lin_vel_xy_exp" in msg and "torque_sq" in msg


def test_reward_term_without_weight_raises_config_error():
    with pytest.raises(ConfigError, match=r"task\.rewards\.lin_vel_z_sq\.weight"):
        Task(TaskConfig(rewards={"lin_vel_z_sq": {}}))


@pytest.mark.parametrize(
    "spec",
    [
        {"weight": 2.0},  # sigma_sq missing
        {"weight": 2.0, "sigma_sq": 0.4, "extra": 1.0},  # unknown parameter
        {"weight": 2.0, "sigma": 0.4},  # misspelt
    ],
)
def test_wrong_reward_parameters_raise_config_error(spec):
    with pytest.raises(ConfigError) as e:
        Task(TaskConfig(rewards={"track_lin_vel_xy_exp": spec}))
    assert "task.rewards.track_lin_vel_xy_exp" in str(e.value) and "sigma_sq" in str(e.value)


def test_parameter_on_a_term_without_parameters_raises_config_error():
    with pytest.raises(ConfigError, match="task.rewards.torque_sq"):
        Task(TaskConfig(rewards={"torque_sq": {"weight": -1.0, "sigma_sq": 0.4}}))


@pytest.mark.parametrize("rng_", [[1.6, 0.3], [0.3], [0.0, 1.0, 2.0]])
def test_bad_command_range_raises_config_error(rng_):
    with pytest.raises(ConfigError, match="task.commands.vx"):
        Task(TaskConfig(commands={"vx": rng_, "vy": [0, 0], "wz": [0, 0]}))


def test_unknown_command_key_raises_config_error():
    with pytest.raises(ConfigError, match="task.commands"):
        Task(TaskConfig(commands={"vx": [0.3, 1.6], "vy": [-0.5, 0.5], "yaw": [-0.5, 0.5]}))


# --- termination ------------------------------------------------------------------------
def test_trunk_contact_terminates():
    task = _task("velocity")
    done = task.terminated(np.array([True, False, True]), np.array([1.0, 1.0, -1.0]))
    np.testing.assert_array_equal(done, [True, False, True])


def test_tilt_beyond_max_tilt_terminates():
    task = _task("velocity", max_tilt_deg=60.0)  # cos 60° = 0.5
    up_z = np.cos(np.deg2rad([0.0, 59.0, 61.0, 120.0, 180.0]))
    done = task.terminated(np.zeros(5, dtype=bool), up_z)
    np.testing.assert_array_equal(done, [False, False, True, True, True])


def test_default_max_tilt_of_90_degrees_terminates_only_past_horizontal():
    task = _task("dash")  # max_tilt_deg 90
    up_z = np.cos(np.deg2rad([0.0, 89.0, 91.0, 180.0]))
    np.testing.assert_array_equal(task.terminated(np.zeros(4, dtype=bool), up_z), [False, False, True, True])


def test_a_batch_step_rewards_pybullets_body_frame_velocity_and_the_mean_squared_torque_per_substep():
    """The reward plumbing of RobotBatch.step against an independent read-out: the trunk's
    velocity from PyBullet rotated by its own rotation matrix, the torques as each world got them."""
    import pybullet as pb

    from a1_softmix.envs.batch import RobotBatch, allocate
    from tests.conftest import make_spec

    spec = make_spec("controller=proposed", num_envs=2, seed=3)
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, 2, buf)
    try:
        batch.reset_all()
        sent = []
        world = batch.worlds[0][0]
        real_apply = world.apply_torques
        world.apply_torques = lambda tau, damping=None: (sent.append(np.array(tau, copy=True)),
                                                         real_apply(tau, damping))[1]
        buf["action"][:] = np.random.default_rng(0).uniform(-0.3, 0.3, buf["action"].shape)
        cmd = buf["command"].copy()
        batch.step()
        assert not (buf["terminated"] | buf["timed_out"]).any()  # no reset between step and read-out
        assert len(sent) == spec.sim.decimation
        tau_sq = np.mean([np.sum(t**2, axis=1) for t in sent], axis=0)
        lin_b, ang_b = np.zeros((2, 3)), np.zeros((2, 3))
        for i, b in enumerate(world.bodies):
            _, quat = pb.getBasePositionAndOrientation(b, physicsClientId=world.client)
            lin, ang = pb.getBaseVelocity(b, physicsClientId=world.client)
            rot = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)  # body -> world
            lin_b[i], ang_b[i] = rot.T @ lin, rot.T @ ang
        r, _ = batch.task.reward(RewardInputs(lin_b, ang_b, cmd, tau_sq))
        dt = spec.sim.dt * spec.sim.decimation
        np.testing.assert_allclose(buf["reward"], (r * dt).astype(np.float32), rtol=1e-5)
        np.testing.assert_allclose(buf["lin_vel_b"], lin_b, rtol=1e-5, atol=1e-6)
        assert buf["reward"].min() > 0  # the tracking terms pay something at a standing start
    finally:
        batch.close()
