"""The physics stays as it was: a flat and an uneven rollout of fixed actions against a stored one.

A change meant only to make things faster (the pool, the worlds, reading state, contacts)
must leave every number of the rollout as it was. A change that means to alter the physics
regenerates the fixture, and says so in its commit:

    python -m tests.test_physics_golden      # rewrites tests/fixtures/physics_golden.npz
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from a1_softmix.envs.batch import RobotBatch, allocate
from tests.conftest import make_spec

FIXTURE = Path(__file__).parent / "fixtures" / "physics_golden.npz"
STEPS = 25  # policy steps (0.5 s): long enough to land, push off and touch down again
CASES = {"flat": ("terrain=flat",), "uneven": ("terrain=uneven",)}


def rollout(*overrides: str) -> np.ndarray:
    """(STEPS, 3, obs) observations of 3 robots under seeded U(-1, 1) actions, one process."""
    spec = make_spec("controller=proposed", *overrides, num_envs=3, seed=11)
    buffers = allocate(spec)
    batch = RobotBatch(spec, 0, spec.num_total, buffers)
    rng = np.random.default_rng(5)
    out = []
    try:
        batch.reset_all()
        for _ in range(STEPS):
            buffers["action"][:] = rng.uniform(-1.0, 1.0, buffers["action"].shape)
            batch.step()
            out.append(buffers["obs"].copy())
    finally:
        batch.close()
    return np.asarray(out)


def test_flat_and_uneven_rollouts_of_fixed_actions_match_the_stored_ones():
    stored = np.load(FIXTURE)
    for name, overrides in CASES.items():
        # bit-identical on one machine and PyBullet build; 1e-9 leaves room for another CPU's libm
        np.testing.assert_allclose(rollout(*overrides), stored[name], rtol=0, atol=1e-9, err_msg=name)


if __name__ == "__main__":
    np.savez_compressed(FIXTURE, **{name: rollout(*o) for name, o in CASES.items()})
    print(f"wrote {FIXTURE}")
