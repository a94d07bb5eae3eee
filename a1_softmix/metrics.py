"""Evaluation metrics: pure functions of per-step traces (numpy)."""

from __future__ import annotations

import numpy as np


def first_episode_mask(done: np.ndarray) -> np.ndarray:
    """(T, n) done flags -> (T, n) bool, True up to and including each robot's first done."""
    after = np.cumsum(done, axis=0) - done  # dones strictly before step t
    return after == 0


def flight_steps(contact: np.ndarray) -> list[int]:
    """Lengths [policy steps] of one foot's flight phases that end in a touchdown.

    A flight is a run of steps out of contact between two steps in contact; steps in the
    air before the first contact or after the last one are no flight.

    Args:
        contact: (T,) bool contact of one foot per step.
    """
    down = np.flatnonzero(np.asarray(contact, dtype=bool))
    return [int(g) for g in np.diff(down) - 1 if g > 0]


def air_times(contact: np.ndarray, dt: float, valid: np.ndarray | None = None) -> list[float]:
    """Durations [s] of each foot's flight phases that end in a touchdown (``flight_steps``).

    Args:
        contact: (T, n, 4) bool foot contact per policy step.
        valid: (T, n) bool, steps to count (the first episode); default all.
    """
    T, n, feet = contact.shape
    valid = np.ones((T, n), bool) if valid is None else valid
    return [steps * dt for r in range(n) for f in range(feet) for steps in flight_steps(contact[valid[:, r], r, f])]


def rmse(err: np.ndarray, mask: np.ndarray) -> float:
    """Root mean square of err over the True entries of mask."""
    e = err[mask]
    return float(np.sqrt(np.mean(e**2))) if e.size else float("nan")


def running_air_time(contact: np.ndarray, dt: float) -> np.ndarray:
    """(T, n, 4) bool contacts -> (T, n, 4) time each foot has been in the air [s] (0 in contact)."""
    out = np.zeros(contact.shape)
    acc = np.zeros(contact.shape[1:])
    for t in range(contact.shape[0]):
        acc = np.where(contact[t], 0.0, acc + dt)
        out[t] = acc
    return out
