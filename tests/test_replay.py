"""The bench's physics floor: a batch's own PyBullet calls, replayed bare, are its physics bit for bit."""

from __future__ import annotations

import numpy as np

from a1_softmix import replay
from a1_softmix.envs.batch import buffer_spec
from tests.conftest import make_spec


def _recording(*overrides: str, num_envs: int, steps: int, amp: float):
    spec = make_spec(*overrides, num_envs=num_envs, seed=5)
    shape, _ = buffer_spec(spec)["action"]
    actions = np.random.default_rng(1).uniform(-amp, amp, (steps, *shape)).astype(np.float32)
    return spec, replay.record(spec, actions)


def _first(rec, kind: str) -> int:
    return next(i for i, c in enumerate(rec.calls) if c[1] == kind)


def test_replayed_torques_and_resets_reproduce_the_batch_trajectory_exactly():
    # Large actions on uneven ground, long enough that robots fall and are reset mid-run:
    # the replay must issue those resets too, or it would drift from the first fall on.
    spec, rec = _recording("terrain=uneven", "env.sim.robots_per_world=2", num_envs=4, steps=60, amp=1.0)
    kinds = [kind for _, kind, _ in rec.calls]
    assert "reset" in kinds, "no robot fell: the test does not exercise mid-run resets"
    assert kinds.count("tau") == kinds.count("q") == 60 * spec.sim.decimation * 2  # 2 worlds
    assert rec.substeps == 4 * 60 * spec.sim.decimation and len(rec.start) == 2
    rate, worst = replay.replay(rec)
    assert rate > 0 and worst == 0.0


def test_replay_with_one_torque_changed_is_not_identical():
    _, rec = _recording(num_envs=2, steps=5, amp=0.0)
    i = _first(rec, "tau")
    k, kind, (tau, damping) = rec.calls[i]
    rec.calls[i] = (k, kind, (tau + 1.0, damping))
    assert replay.replay(rec)[1] > 1e-6


def test_replay_without_a_mid_run_reset_is_not_identical():
    _, rec = _recording("terrain=uneven", "env.sim.robots_per_world=2", num_envs=4, steps=60, amp=1.0)
    del rec.calls[_first(rec, "reset")]
    assert replay.replay(rec)[1] > 1e-6
