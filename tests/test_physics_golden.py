"""The physics stays as it was: a flat and an uneven rollout of fixed actions against a stored one.

A change meant only to make things faster (the pool, the worlds, reading state, contacts)
must leave every number of the rollout as it was. A change that means to alter the physics
regenerates the fixture, and says so in its commit:

    python -m tests.test_physics_golden           # adds (or replaces) this CPU's variant
    python -m tests.test_physics_golden --reset   # only this CPU's variant: after a physics change

Bullet's floating point differs between CPU kinds (an AMD EPYC and the CPU the first fixture came
from part by 0.25 after the first contacts: a chaotic rollout amplifies the last bit), so the
fixture holds one variant per CPU kind the code was checked on (``<case>@<cpu>``; the first,
unnamed, is ``<case>``). A rollout must match one variant bit for bit (1e-9); a change to the
physics matches none.
"""

from __future__ import annotations

import re
import sys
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


def cpu_name() -> str:
    """This machine's CPU model, as a fixture key suffix (/proc/cpuinfo; 'unknown' elsewhere)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
        model = re.search(r"^model name\s*:\s*(.+)$", text, re.M).group(1)
    except (OSError, AttributeError):
        return "unknown"
    return re.sub(r"[^A-Za-z0-9]+", "_", model).strip("_")


def test_flat_and_uneven_rollouts_of_fixed_actions_match_the_stored_ones():
    stored = np.load(FIXTURE)
    for name, overrides in CASES.items():
        got = rollout(*overrides)
        variants = [k for k in stored.files if k == name or k.startswith(name + "@")]
        # bit-identical on one CPU kind and PyBullet build; 1e-9 leaves room for another libm
        diffs = {k: float(np.abs(got - stored[k]).max()) for k in variants}
        assert min(diffs.values()) <= 1e-9, f"{name}: no stored variant matches (max |diff| per variant: {diffs})"


if __name__ == "__main__":
    old = {} if "--reset" in sys.argv or not FIXTURE.exists() else dict(np.load(FIXTURE))
    here = {f"{name}@{cpu_name()}": rollout(*o) for name, o in CASES.items()}
    np.savez_compressed(FIXTURE, **{**old, **here})
    print(f"wrote {FIXTURE}: {sorted(here)} added")
