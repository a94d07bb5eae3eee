"""The bench's physics floor: a batch's own PyBullet calls, replayed bare, are its physics bit for bit."""

from __future__ import annotations

import numpy as np

from a1_softmix import replay
from a1_softmix.envs.batch import buffer_spec
from a1_softmix.sim.actuator import Actuator
from tests.conftest import make_spec


def test_replayed_torques_and_resets_reproduce_the_batch_trajectory_exactly():
    # Large actions on uneven ground, long enough that robots fall and are reset mid-run:
    # the replay must issue those resets too, or it would drift from the first fall on.
    spec = make_spec("terrain=uneven", "env.sim.robots_per_world=2", num_envs=4, seed=5)
    shape, _ = buffer_spec(spec)["action"]
    actions = np.random.default_rng(1).uniform(-1, 1, (60, *shape)).astype(np.float32)
    rec = replay.record(spec, actions)
    kinds = [kind for _, kind, _ in rec.calls]
    assert "reset" in kinds, "no robot fell: the test does not exercise mid-run resets"
    assert kinds.count("tau") == kinds.count("q") == 60 * spec.sim.decimation * 2  # 2 worlds
    assert rec.substeps == 4 * 60 * spec.sim.decimation
    motors = Actuator(spec.actuator)
    rate, worst = replay.replay(rec, motors.pybullet_clamp, motors.armature)
    assert rate > 0 and worst == 0.0


def test_replay_with_other_torques_is_not_identical():
    # The check can fail: one perturbed torque moves the trajectory.
    spec = make_spec(num_envs=2, seed=5)
    shape, _ = buffer_spec(spec)["action"]
    rec = replay.record(spec, np.zeros((5, *shape), np.float32))
    k, kind, tau = next(c for c in rec.calls if c[1] == "tau")
    rec.calls[rec.calls.index((k, kind, tau))] = (k, kind, tau + 1.0)
    motors = Actuator(spec.actuator)
    _, worst = replay.replay(rec, motors.pybullet_clamp, motors.armature)
    assert worst > 1e-6
