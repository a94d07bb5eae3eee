"""The multi-process pool: same numbers as one process, clear errors, nothing left behind."""

from __future__ import annotations

import os
import signal
import time

import numpy as np
import psutil
import pytest

from a1_softmix.envs.batch import RobotBatch, allocate
from a1_softmix.envs.pool import RobotPool, WorkerError, split_rows
from tests.conftest import make_spec


def _rollout(spec, workers: int, steps: int = 15) -> dict[str, np.ndarray]:
    pool = RobotPool(spec, workers)
    try:
        pool.reset()
        rng = np.random.default_rng(7)
        out = {"obs": [], "reward": [], "done": []}
        for _ in range(steps):
            pool.buffers["action"][:] = rng.uniform(-1, 1, pool.buffers["action"].shape)
            pool.step()
            out["obs"].append(pool.buffers["obs"].copy())
            out["reward"].append(pool.buffers["reward"].copy())
            out["done"].append(pool.buffers["terminated"] | pool.buffers["timed_out"])
        return {k: np.asarray(v) for k, v in out.items()}
    finally:
        pool.close()


def test_split_rows_covers_every_robot_once():
    assert split_rows(10, 3) == [(0, 3), (3, 7), (7, 10)]
    assert split_rows(4, 4) == [(0, 1), (1, 2), (2, 3), (3, 4)]


def test_pool_of_two_workers_equals_single_process_for_the_same_seed():
    spec = make_spec("controller=proposed", "env.sim.robots_per_world=2", num_envs=6, seed=3)
    one = _rollout(spec, 0)
    two = _rollout(spec, 2)
    for k in one:
        np.testing.assert_array_equal(one[k], two[k], err_msg=k)


def test_robots_per_world_does_not_change_the_physics():
    a = _rollout(make_spec("env.sim.robots_per_world=1", num_envs=4), 0, steps=10)
    b = _rollout(make_spec("env.sim.robots_per_world=4", num_envs=4), 0, steps=10)
    np.testing.assert_array_equal(a["obs"], b["obs"])


def test_killed_worker_raises_a_clear_error_within_seconds():
    pool = RobotPool(make_spec(num_envs=4), 2, timeout_s=30)
    try:
        pool.reset()
        os.kill(pool.pids[1], signal.SIGKILL)
        t0 = time.time()
        with pytest.raises(WorkerError, match="worker 1"):
            pool.step()
        assert time.time() - t0 < 5
    finally:
        pool.close()


def test_close_leaves_no_worker_process_behind():
    pool = RobotPool(make_spec(num_envs=4), 2)
    pids = pool.pids
    pool.step()
    pool.close()
    time.sleep(0.2)
    alive = [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
    assert alive == []


def test_worker_that_fails_to_build_reports_why(monkeypatch):
    def broken(*args, **kwargs):
        raise RuntimeError("cannot load the robot")

    monkeypatch.setattr("a1_softmix.envs.pool.RobotBatch", broken)  # workers are forked
    with pytest.raises(WorkerError, match="worker 0 .*cannot load the robot"):
        RobotPool(make_spec(num_envs=2), 1)


def test_a_worker_that_fails_mid_run_names_its_error_and_leaves_nothing_behind(monkeypatch):
    from multiprocessing import shared_memory

    def broken(self):
        raise RuntimeError("contact solver blew up")

    monkeypatch.setattr("a1_softmix.envs.pool.RobotBatch.step", broken)  # workers are forked
    pool = RobotPool(make_spec(num_envs=4), 2)
    pids, shm_name = pool.pids, pool._shm.name
    with pytest.raises(WorkerError, match=r"worker [01] .*failed during 'step': RuntimeError: contact solver blew up"):
        pool.step()
    time.sleep(0.2)
    assert [p for p in pids if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE] == []
    with pytest.raises(FileNotFoundError):  # the shared memory is unlinked
        shared_memory.SharedMemory(name=shm_name)


def test_a_worker_that_hangs_is_named_after_the_timeout(monkeypatch):
    def hang(self):
        time.sleep(60)

    monkeypatch.setattr("a1_softmix.envs.pool.RobotBatch.step", hang)
    pool = RobotPool(make_spec(num_envs=2), 1, timeout_s=1)
    pids = pool.pids
    t0 = time.time()
    with pytest.raises(WorkerError, match=r"workers \[0\] gave no reply to 'step' in 1 s"):
        pool.step()
    assert time.time() - t0 < 12  # 1 s, then close(): 5 s for the worker to answer, then SIGTERM
    assert not any(psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE for p in pids)


@pytest.mark.parametrize("bad", [np.nan, 1e39], ids=["nan", "inf_in_float32"])
def test_non_finite_state_is_reset_counted_and_never_reaches_the_learner(bad):
    spec = make_spec(num_envs=3)
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, 3, buf)
    batch.reset_all()
    world = batch.worlds[0][0]
    real_read = world.read_base

    def poisoned(state, sl):  # robot 1's base velocity comes back NaN, or too big for float32, once
        real_read(state, sl)
        state.base_lin_vel[1] = bad

    world.read_base = poisoned
    batch.step()
    world.read_base = real_read
    assert buf["nonfinite"].tolist() == [0, 1, 0]
    assert buf["terminated"].tolist() == [False, True, False]
    assert np.isfinite(buf["obs"]).all() and np.isfinite(buf["reward"]).all()
    assert buf["obs"].dtype == np.float32 and buf["reward"].dtype == np.float32
    assert buf["ep_len"][1] == 0  # it started a new episode
    batch.step()
    assert buf["nonfinite"].tolist() == [0, 1, 0]
    batch.close()


def test_time_out_ends_episodes_at_the_configured_length():
    spec = make_spec(num_envs=2)
    spec.task.episode_s = 0.1  # 5 policy steps
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, 2, buf)
    batch.reset_all()
    flags = []
    for _ in range(5):
        batch.step()
        flags.append(bool(buf["timed_out"][0]))
    assert flags == [False, False, False, False, True]
    assert buf["ep_len"][0] == 0
    # a robot that falls on the last step has fallen, not timed out (PPO bootstraps only time-outs)
    for _ in range(4):
        batch.step()
    real = batch.task.terminated
    batch.task.terminated = lambda contact, up_z: np.array([True, False])
    batch.step()
    batch.task.terminated = real
    assert buf["terminated"].tolist() == [True, False] and buf["timed_out"].tolist() == [False, True]
    batch.close()


def test_visual_meshes_change_no_physics():
    with_meshes = _rollout(make_spec("env.sim.visual_shapes=true", num_envs=2), 0, steps=10)
    without = _rollout(make_spec("env.sim.visual_shapes=false", num_envs=2), 0, steps=10)
    np.testing.assert_array_equal(with_meshes["obs"], without["obs"])


def _running(procs: list[psutil.Process]) -> list[psutil.Process]:
    out = []
    for c in procs:
        try:
            if c.is_running() and c.status() != psutil.STATUS_ZOMBIE:
                out.append(c)
        except psutil.NoSuchProcess:
            pass
    return out


def _cmdline(proc) -> list[str] | None:
    """A child's command line, None if it ended meanwhile (the trainer's short-lived `git` calls)."""
    try:
        return proc.cmdline()
    except (psutil.NoSuchProcess, psutil.ZombieProcess):
        return None


def test_workers_of_a_sigkilled_trainer_exit_within_seconds(tmp_path):
    """SIGKILL runs no cleanup: the workers must notice by themselves (pipe EOF, PDEATHSIG)."""
    import subprocess
    import sys

    from tests.conftest import ROOT

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    cmd = [sys.executable, "-m", "a1_softmix.train", "+task=velocity", "scale=smoke", "env.num_workers=2",
           "train.max_iterations=1000", "train.save_interval=1000"]
    p = subprocess.Popen(cmd, cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    trainer, left = psutil.Process(p.pid), []
    try:
        deadline, workers = time.time() + 120, []
        while len(workers) < 2 and time.time() < deadline and p.poll() is None:
            time.sleep(0.2)
            # forked, so a worker's command line is the trainer's (the resource tracker's is not)
            workers = [c for c in trainer.children() if _cmdline(c) == trainer.cmdline()]
        assert len(workers) == 2, "the trainer's workers did not start"
        time.sleep(1)  # into the rollouts
        left = trainer.children(recursive=True)  # the workers, the resource tracker, ...
        p.kill()
        p.wait(timeout=5)
        t0 = time.time()
        while _running(left) and time.time() - t0 < 5:
            time.sleep(0.05)
        assert _running(left) == [], "still running 5 s after the trainer's SIGKILL"
    finally:
        p.kill()
        for c in _running(left):
            c.kill()


def test_the_vecenvs_episode_length_is_what_the_robots_count_from():
    """rsl-rl may set episode_length_buf (legged_gym randomises it): the workers take it over,
    so robots one step short of the limit time out on the next step, and the log names them."""
    import torch

    from a1_softmix.envs.vecenv import A1VecEnv

    spec = make_spec(num_envs=3)
    env = A1VecEnv(spec, 0)
    try:
        env.episode_length_buf[:] = torch.tensor([env.max_episode_length - 1, 0, env.max_episode_length - 1])
        _, _, dones, extras = env.step(torch.zeros(3, env.num_actions))
        assert dones.tolist() == [1, 0, 1] and extras["time_outs"].tolist() == [True, False, True]
        assert env.episode_length_buf.tolist() == [0, 1, 0]  # read back: the two restarted
        log = extras["log"]
        assert log["/episode/fall_rate"].tolist() == [0.0, 0.0]  # two episodes ended, neither fell
        assert set(k for k in log if k.startswith("/reward/")) == {f"/reward/{n}" for n in env.term_names}
        assert all(len(log[f"/reward/{n}"]) == 2 for n in env.term_names)
    finally:
        env.close()
