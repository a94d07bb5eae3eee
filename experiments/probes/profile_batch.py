"""Probe: where does a worker's time go? cProfile of one in-process robot batch under training-like actions.

Answer recorded in results/profile/batch_<terrain>.json and docs/speed.md ("Where a worker's
time goes": stepSimulation 71%, per-robot joint reads and writes 14%).

    python -m experiments.probes.profile_batch [--robots 128] [--steps 40] [--terrain flat|uneven] \
        [--out results/profile_batch_<terrain>.json]

A pool worker runs exactly this batch (tests/test_pool.py: bit-identical), so the shares of
its wall time (PyBullet's stepSimulation, the per-robot joint reads and torque writes, base
and contact reads, everything else) say what the pool costs around the physics. Builtin calls
are timed as they are; the Python around them pays cProfile's overhead, so "the rest" is an
upper bound. Run it on an idle machine.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
import time
from pathlib import Path

from a1_softmix import cli
from a1_softmix.bench import bench_actions, compose_cfg, train_like_actions
from a1_softmix.config import batch_spec
from a1_softmix.envs.batch import RobotBatch, allocate

# builtin -> the share it is reported under
GROUPS = {"stepSimulation": "step_simulation", "getJointStates": "joint_io", "setJointMotorControlArray": "joint_io",
          "getContactPoints": "base_contact_reads", "getBasePositionAndOrientation": "base_contact_reads",
          "getBaseVelocity": "base_contact_reads"}


def profile(terrain: str, robots: int, steps: int) -> dict:
    spec = batch_spec(compose_cfg(f"terrain={terrain}"), robots, 0)
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, robots, buf)
    actions = bench_actions(spec, steps, train_like_actions)
    prof = cProfile.Profile()
    try:
        batch.reset_all()
        t0 = time.perf_counter()
        prof.enable()
        for a in actions:
            buf["action"][:] = a
            batch.step()
        prof.disable()
        wall = time.perf_counter() - t0
    finally:
        batch.close()
    shares = dict.fromkeys(sorted(set(GROUPS.values())), 0.0)
    for (_, _, name), (_, _, tottime, _, _) in pstats.Stats(prof).stats.items():
        key = next((g for b, g in GROUPS.items() if name == f"<built-in method pybullet.{b}>"), None)
        if key:
            shares[key] += tottime / wall
    shares["rest"] = 1.0 - sum(shares.values())
    return {"terrain": terrain, "robots": robots, "steps": steps, "wall_s": round(wall, 3),
            "substeps_per_s": round(robots * steps * spec.sim.decimation / wall, 1),
            "share_of_wall": {k: round(v, 4) for k, v in shares.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--robots", type=int, default=128)
    ap.add_argument("--steps", type=int, default=40)
    ap.add_argument("--terrain", choices=("flat", "uneven"), default="flat")
    ap.add_argument("--out", type=Path, default=None)
    a = ap.parse_args()
    res = profile(a.terrain, a.robots, a.steps)
    cli.write_result(res, "experiments.probes.profile_batch", a.out)


if __name__ == "__main__":
    main()
