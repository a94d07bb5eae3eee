"""Record the PyBullet work of a robot batch and replay it bare: the benchmark's physics floor.

A batch's physics is set by what it hands PyBullet: the torques of every substep and the
resets of every robot. ``record`` runs a batch in one process and keeps those calls (and the
joint angles read after each substep); ``replay`` builds the same worlds again and issues the
same calls with nothing else in between: no controller stack, task, observation, base or
contact reads, or worker processes. The replay reproduces the recorded joint trajectory
(``replay`` returns the largest difference, 0 when bit-identical), and the pool is
bit-identical to one process (tests/test_pool.py), so the replay's rate is that of the pool's
own physics work and the pool's rate over it is the cost of everything around the physics.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from a1_softmix.envs.batch import BatchSpec, RobotBatch, allocate, make_worlds
from a1_softmix.sim.actuator import Actuator
from a1_softmix.sim.world import World  # the protocol


@dataclass
class Recording:
    """What one batch handed PyBullet, world by world.

    start: per world, the reset_robots arguments of the batch's reset_all: idx (m,),
        base_pos (m, 3) [m], base_quat (m, 4), q (m, 12) [rad].
    calls: one list over all worlds in call order, (world index, kind, payload) with kind
        "tau" (m, 12) [N·m] (applied, then one physics step: ``RobotBatch.step`` steps each
        world right after setting its torques), "q" (m, 12) [rad] read after that step, or
        "reset" (the arguments above, for the robots reset mid-run).
    """

    spec: BatchSpec
    start: list = field(default_factory=list)
    calls: list = field(default_factory=list)
    substeps: int = 0  # robot substeps recorded


def record(spec: BatchSpec, actions: np.ndarray) -> Recording:
    """Run ``spec``'s robots (all in this process) through ``actions`` (steps, n, A)."""
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, spec.num_total, buf)
    rec = Recording(spec)
    try:
        for k, (w, _) in enumerate(batch.worlds):
            _wrap(w, k, rec)
        batch.reset_all()
        starts = {k: p for (k, kind, p) in rec.calls if kind == "reset"}
        if sorted(starts) != list(range(len(batch.worlds))) or len(rec.calls) != len(starts):
            raise RuntimeError("reset_all did not reset each world exactly once: cannot record a start")
        rec.start = [starts[k] for k in range(len(batch.worlds))]
        rec.calls.clear()
        for a in actions:
            buf["action"][:] = a
            batch.step()
        rec.substeps = spec.num_total * len(actions) * spec.sim.decimation
    finally:
        batch.close()
    return rec


def _wrap(w: World, k: int, rec: Recording) -> None:
    apply, reset, read = w.apply_torques, w.reset_robots, w.read_joints

    def apply_torques(tau, damping=None):
        rec.calls.append((k, "tau", (np.array(tau), None if damping is None else np.array(damping))))
        apply(tau, damping)

    def reset_robots(idx, *args, **kw):
        if kw:  # base velocities: the batch never sets them, and the replay would not either
            raise NotImplementedError(f"recording reset_robots({', '.join(kw)}=...)")
        rec.calls.append((k, "reset", (np.array(idx), *[np.array(a) for a in args])))
        reset(idx, *args)

    def read_joints(q, dq):
        read(q, dq)
        rec.calls.append((k, "q", np.array(q)))

    w.apply_torques, w.reset_robots, w.read_joints = apply_torques, reset_robots, read_joints


def replay(rec: Recording) -> tuple[float, float]:
    """Issue the recorded calls on fresh worlds: (robot substeps/s, largest |q - recorded q| [rad])."""
    worlds = [w for w, _ in make_worlds(rec.spec, 0, rec.spec.num_total, Actuator(rec.spec.actuator))]
    try:
        for w, args in zip(worlds, rec.start, strict=True):
            w.reset_robots(*args)
        qs = [np.zeros((w.n, 12)) for w in worlds]
        dqs = [np.zeros((w.n, 12)) for w in worlds]
        worst = 0.0
        t0 = time.perf_counter()
        for k, kind, p in rec.calls:
            w = worlds[k]
            if kind == "tau":
                w.apply_torques(*p)
                w.step()
                w.read_joints(qs[k], dqs[k])
            elif kind == "reset":
                w.reset_robots(*p)
            else:  # the check (well under 1% of the replay) stays inside the timing
                worst = max(worst, float(np.abs(qs[k] - p).max()))
        wall = time.perf_counter() - t0
    finally:
        for w in worlds:
            w.close()
    return rec.substeps / wall, worst
