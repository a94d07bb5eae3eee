"""Pure, vectorised leg kinematics of the A1 (numpy).

Frames: each leg's *hip frame* has its origin at the hip joint and the trunk's axes
(x forward, y left, z up). Joint angles follow ``robot`` order (hip, thigh, calf) with
A1 signs; all lengths in metres, angles in radians.

``leg_ik`` implements the paper's closed form (Sec. III.C) with the corrections in
shared/FACTS.md: the hip offset l0 (not l1) in the second atan2 of θ0, the paper's own
leg frame (x right, y down, z forward; A1 joints = (θ0, -θ1, -θ2)), θ0 wrapped into
(-π, π], and clamps that make the map total.
"""

from __future__ import annotations

import numpy as np

from a1_softmix import robot

_SIDE = robot.LEG_SIDE  # (4,)
_REACH = np.sqrt(robot.L0**2 + robot.L1**2 + robot.L2**2 + 2 * robot.L1 * robot.L2)
_BOX = 1.0  # inputs are clipped to ±1 m first, so squares cannot overflow


def _legs(q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    q = np.asarray(q, dtype=np.float64).reshape(*np.shape(q)[:-1], robot.NUM_LEGS, 3)
    return q[..., 0], q[..., 1], q[..., 2]


def leg_fk(q: np.ndarray) -> np.ndarray:
    """Toe positions in each hip frame.

    Args:
        q: joint angles (..., 12) [rad], robot joint order.
    Returns:
        (..., 4, 3) toe-sphere centres [m] in the hip frames (x fwd, y left, z up).
    """
    q0, q1, q2 = _legs(q)
    l0, l1, l2 = robot.L0, robot.L1, robot.L2
    x = -l1 * np.sin(q1) - l2 * np.sin(q1 + q2)
    d = l1 * np.cos(q1) + l2 * np.cos(q1 + q2)
    y = _SIDE * l0 * np.cos(q0) + d * np.sin(q0)
    z = _SIDE * l0 * np.sin(q0) - d * np.cos(q0)
    return np.stack([x, y, z], axis=-1)


def leg_jacobian(q: np.ndarray) -> np.ndarray:
    """d(toe position)/d(joint angles) for each leg.

    Args:
        q: joint angles (..., 12) [rad].
    Returns:
        (..., 4, 3, 3): J[..., leg, i, j] = d p_i / d q_j [m/rad], p in the hip frame.
        Stance torques from a foot force f (world axes rotated into the trunk frame)
        are τ_leg = J_leg^T f.
    """
    q0, q1, q2 = _legs(q)
    l0, l1, l2 = robot.L0, robot.L1, robot.L2
    s0, c0 = np.sin(q0), np.cos(q0)
    s1, s12 = np.sin(q1), np.sin(q1 + q2)
    c1, c12 = np.cos(q1), np.cos(q1 + q2)
    d = l1 * c1 + l2 * c12
    dd1 = -l1 * s1 - l2 * s12  # dd/dq1
    dd2 = -l2 * s12  # dd/dq2
    zero = np.zeros_like(q0)
    J = np.stack(
        [
            np.stack([zero, -l1 * c1 - l2 * c12, -l2 * c12], axis=-1),
            np.stack([-_SIDE * l0 * s0 + d * c0, dd1 * s0, dd2 * s0], axis=-1),
            np.stack([_SIDE * l0 * c0 + d * s0, -dd1 * c0, -dd2 * c0], axis=-1),
        ],
        axis=-2,
    )
    return J


def leg_ik(p: np.ndarray) -> np.ndarray:
    """Joint angles that put each toe at ``p`` (the paper's formula, made total).

    Any input, NaN and ±inf included, gives finite angles inside the joint limits.
    Targets inside the remap's identity region (at least l0 below the hip, within full
    reach, and reachable within the joint limits) are met exactly.

    Args:
        p: toe targets (..., 4, 3) [m] in the hip frames (x fwd, y left, z up).
    Returns:
        (..., 12) joint angles [rad], robot joint order.
    """
    p = np.clip(np.nan_to_num(np.asarray(p, dtype=np.float64), nan=0.0), -_BOX, _BOX)
    l0, l1, l2 = robot.L0, robot.L1, robot.L2
    # The paper's leg frame: x to the robot's right, y down, z forward.
    x, y, z = -p[..., 1], -p[..., 2], p[..., 0]
    # Paper remap: keep the toe at least l0 below the hip, then inside full reach.
    y = np.maximum(y, l0)
    norm = np.sqrt(x * x + y * y + z * z)
    scale = np.where(norm > _REACH, _REACH / np.maximum(norm, 1e-12), 1.0)
    x, y, z = x * scale, y * scale, z * scale

    D = np.clip((x * x + y * y + z * z - l0**2 - l1**2 - l2**2) / (2 * l1 * l2), -1.0, 1.0)
    th2 = -np.arctan2(-np.sqrt(1.0 - D * D), D)
    r = np.sqrt(np.maximum(x * x + y * y - l0**2, 0.0))
    th1 = np.arctan2(z, r) - np.arctan2(l2 * np.sin(th2), l1 + l2 * np.cos(th2))
    # Corrected θ0: left legs use -l0, right legs +l0 (the paper prints l1).
    th0 = -np.arctan2(-y, x) - np.arctan2(r, -_SIDE * l0)
    th0 = np.mod(th0 + np.pi, 2 * np.pi) - np.pi  # wrap into [-π, π)
    q = np.stack([th0, -th1, -th2], axis=-1).reshape(*p.shape[:-2], robot.NUM_JOINTS)
    return np.clip(q, robot.JOINT_LOWER, robot.JOINT_UPPER)
