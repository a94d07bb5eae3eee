"""Record the PyBullet work of a robot batch and replay it bare: the benchmark's physics floor.

A batch's physics is set by what it hands PyBullet: the torques of every substep and the
resets of every robot. ``record`` runs a batch in process and keeps those calls (and the
joint angles read after each substep); ``replay`` makes the same worlds again and issues
the same calls with nothing else in between (no controller stack, task, observation or
worker processes). The replay's trajectory is bit-identical to the batch's (the bench
reports the largest difference, 0 when so), so its rate is the cost of the batch's own
physics work, and the batch's rate over it is the cost of everything around the physics.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from a1_softmix.envs.batch import BatchSpec, RobotBatch, allocate
from a1_softmix.sim.world import World


@dataclass
class Recording:
    """Per world, in call order: ("tau", (k, 12) [N·m]), ("reset", reset_robots args), and
    ("q", (k, 12) [rad]) the joint angles read after each substep."""

    spec: BatchSpec
    start: list = field(default_factory=list)  # per world: reset_robots args of reset_all
    calls: list = field(default_factory=list)  # (world index, kind, payload), in order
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
        rec.start = [p for (k, kind, p) in rec.calls if kind == "reset"]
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

    def apply_torques(tau):
        rec.calls.append((k, "tau", np.array(tau)))
        apply(tau)

    def reset_robots(idx, *args, **kw):
        rec.calls.append((k, "reset", (np.array(idx), *[np.array(a) for a in args])))
        reset(idx, *args, **kw)

    def read_joints(q, dq):
        read(q, dq)
        rec.calls.append((k, "q", np.array(q)))

    w.apply_torques, w.reset_robots, w.read_joints = apply_torques, reset_robots, read_joints


def _worlds(spec: BatchSpec, clamp, armature) -> list[World]:
    per = max(1, spec.sim.robots_per_world)
    n = spec.num_total
    return [World(np.arange(a, min(a + per, n)), n, spec.sim, spec.terrain, clamp, armature)
            for a in range(0, n, per)]


def replay(rec: Recording, clamp: float | None, armature: float = 0.0) -> tuple[float, float]:
    """Issue the recorded calls on fresh worlds: (robot substeps/s, largest |q - recorded q| [rad]).

    clamp, armature: the actuator's PyBullet joint speed clamp and rotor inertia, as the batch
    built its worlds with (``Actuator.pybullet_clamp``, ``Actuator.armature``)."""
    worlds = _worlds(rec.spec, clamp, armature)
    try:
        for w, args in zip(worlds, rec.start):
            w.reset_robots(*args)
        qs = [np.zeros((w.n, 12)) for w in worlds]
        dqs = [np.zeros((w.n, 12)) for w in worlds]
        worst = 0.0
        t0 = time.perf_counter()
        for k, kind, p in rec.calls:
            w = worlds[k]
            if kind == "tau":
                w.apply_torques(p)
                w.step()
                w.read_joints(qs[k], dqs[k])
            elif kind == "reset":
                w.reset_robots(*p)
            else:  # the check costs a subtraction per substep, inside the timing as a read would
                worst = max(worst, float(np.abs(qs[k] - p).max()))
        wall = time.perf_counter() - t0
    finally:
        for w in worlds:
            w.close()
    return rec.substeps / wall, worst
