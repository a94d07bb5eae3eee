"""Trot scheduler: which feet are on the ground now and over the MPC horizon.

Each robot carries one gait phase in [0, 1) that advances by dt / period. Leg ``i`` is
at leg phase ``(phase + offset_i) mod 1`` and stands while that is below the duty
factor. The stance time shortens with the commanded speed (shorter, quicker steps keep
the stride inside the legs' reach at 1.6 m/s); the swing time is fixed.
"""

from __future__ import annotations

import numpy as np

# Trot: the diagonal pairs FR+RL and FL+RR alternate (legs in robot order FR, FL, RR, RL).
TROT_OFFSETS = np.array([0.0, 0.5, 0.5, 0.0])


def stance_time(speed: np.ndarray, t_max: float, t_min: float, slope: float) -> np.ndarray:
    """Stance duration for a commanded planar speed.

    Args:
        speed: (n,) commanded planar speed [m/s].
        t_max: stance time at standstill [s]; t_min: shortest stance time [s];
        slope: shortening per unit speed [s per m/s].
    Returns:
        (n,) stance durations [s].
    """
    return np.clip(t_max - slope * np.abs(speed), t_min, t_max)


def leg_phases(phase: np.ndarray, offsets: np.ndarray = TROT_OFFSETS) -> np.ndarray:
    """(n,) gait phases -> (n, 4) leg phases in [0, 1)."""
    return np.mod(phase[:, None] + offsets, 1.0)


class TrotGait:
    """Phase bookkeeping for ``n`` robots.

    Args:
        n: number of robots.
        swing_time: swing duration [s].
        stance_max, stance_min [s], stance_slope [s per m/s]: see ``stance_time``.
    """

    def __init__(
        self, n: int, swing_time: float, stance_max: float, stance_min: float, stance_slope: float
    ):
        self.swing_time = swing_time
        self.stance_max, self.stance_min, self.stance_slope = stance_max, stance_min, stance_slope
        self.phase = np.zeros(n)  # (n,) gait phase in [0, 1)
        self.stance = np.full(n, stance_max)  # (n,) current stance duration [s]

    def reset(self, ids: np.ndarray) -> None:
        self.phase[ids] = 0.0

    @property
    def period(self) -> np.ndarray:
        """(n,) gait period [s]."""
        return self.stance + self.swing_time

    @property
    def duty(self) -> np.ndarray:
        """(n,) fraction of the period a foot is on the ground."""
        return self.stance / self.period

    def set_speed(self, speed: np.ndarray) -> None:
        """Adapt the stance time to the commanded planar speed (n,) [m/s]."""
        self.stance = stance_time(speed, self.stance_max, self.stance_min, self.stance_slope)

    def advance(self, dt: float, moving: np.ndarray | None = None) -> None:
        """Move the phase on by ``dt`` [s] for the robots where ``moving`` (n,) bool is
        set (all if None); the phase, not the time, is integrated, so a changing period
        never makes a leg jump."""
        step = dt / self.period if moving is None else np.where(moving, dt / self.period, 0.0)
        self.phase = np.mod(self.phase + step, 1.0)

    def contact(self, lookahead: np.ndarray | float = 0.0) -> np.ndarray:
        """Scheduled contact ``lookahead`` seconds ahead.

        Args:
            lookahead: scalar or (k,) times ahead [s].
        Returns:
            (n, 4) bool for a scalar lookahead, else (n, k, 4) bool.
        """
        la = np.atleast_1d(np.asarray(lookahead, dtype=np.float64))
        future = self.phase[:, None] + la[None, :] / self.period[:, None]  # (n, k)
        lp = np.mod(future[..., None] + TROT_OFFSETS, 1.0)  # (n, k, 4)
        c = lp < self.duty[:, None, None]
        return c[:, 0] if np.ndim(lookahead) == 0 else c

    def swing_progress(self) -> np.ndarray:
        """(n, 4) progress through the current swing in [0, 1] (0 for stance legs)."""
        lp = leg_phases(self.phase)
        d = self.duty[:, None]
        return np.where(lp < d, 0.0, (lp - d) / (1.0 - d))

    def swing_time_left(self) -> np.ndarray:
        """(n, 4) time until touchdown [s] for swing legs, 0 for stance legs."""
        return (1.0 - self.swing_progress()) * self.swing_time * ~self.contact()

    def stance_elapsed(self) -> np.ndarray:
        """(n, 4) time since the scheduled touchdown [s] for stance legs, 0 for swing legs."""
        lp = leg_phases(self.phase)
        return np.where(lp < self.duty[:, None], lp * self.period[:, None], 0.0)
