"""Reward terms: pure functions of one policy step's body-frame motion.

Each term maps ``RewardInputs`` (n robots) to (n,) values; conf/task/*.yaml lists the
terms with a weight and their parameters. The task's per-step reward is
r = Σ weight · term (then max(0, r) where the task clips), and the env multiplies it
by the policy time step (0.02 s) so an episode's return is Σ r · dt (a perfect 20 s
velocity episode scores 60).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class RewardInputs:
    lin_vel_b: np.ndarray  # (n, 3) base linear velocity, body frame [m/s]
    ang_vel_b: np.ndarray  # (n, 3) base angular velocity, body frame [rad/s]
    command: np.ndarray  # (n, 3) commanded (vx, vy, wz), body frame
    tau_sq: np.ndarray  # (n,) Σ_j τ_j² [N²·m²], mean over the policy step's substeps


def track_lin_vel_xy_exp(x: RewardInputs, sigma_sq: float) -> np.ndarray:
    """exp(-((vx - vx*)² + (vy - vy*)²) / sigma_sq)."""
    err = np.sum((x.lin_vel_b[:, :2] - x.command[:, :2]) ** 2, axis=1)
    return np.exp(-err / sigma_sq)


def track_ang_vel_z_exp(x: RewardInputs, sigma_sq: float) -> np.ndarray:
    """exp(-(wz - wz*)² / sigma_sq)."""
    return np.exp(-((x.ang_vel_b[:, 2] - x.command[:, 2]) ** 2) / sigma_sq)


def lin_vel_z_sq(x: RewardInputs) -> np.ndarray:
    """vz² [m²/s²]."""
    return x.lin_vel_b[:, 2] ** 2


def ang_vel_z_sq(x: RewardInputs) -> np.ndarray:
    """wz² [rad²/s²]."""
    return x.ang_vel_b[:, 2] ** 2


def forward_vel_pos(x: RewardInputs) -> np.ndarray:
    """max(0, vx) [m/s]."""
    return np.maximum(0.0, x.lin_vel_b[:, 0])


def torque_sq(x: RewardInputs) -> np.ndarray:
    """Σ τ² [N²·m²]."""
    return x.tau_sq


TERMS = {
    f.__name__: f
    for f in (track_lin_vel_xy_exp, track_ang_vel_z_exp, lin_vel_z_sq, ang_vel_z_sq, forward_vel_pos, torque_sq)
}
