"""Vectorised rotation helpers. Quaternions are (x, y, z, w), PyBullet's order, unit norm,
and rotate body-frame vectors into the world frame."""

from __future__ import annotations

import numpy as np


def quat_to_matrix(quat) -> np.ndarray:
    """(..., 4) quaternions (x, y, z, w) -> (..., 3, 3) rotation matrices R, body -> world
    (a body vector v is R @ v in the world). A tuple or list of four gives one (3, 3)."""
    x, y, z, w = np.moveaxis(np.asarray(quat, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """(..., 3, 3) body -> world rotations -> (..., 3) roll, pitch, yaw [rad], Z-Y-X
    convention (R = Rz(yaw) Ry(pitch) Rx(roll)); pitch in [-pi/2, pi/2]."""
    roll = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    pitch = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    return np.stack([roll, pitch, yaw], -1)


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of vectors (..., 3), broadcast: np.cross's arithmetic, bit for bit, without its
    axis handling, which costs more than the products for the few rows of a world."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a1 * b2, a2 * b1, out=out[..., 0])
    np.subtract(a2 * b0, a0 * b2, out=out[..., 1])
    np.subtract(a0 * b1, a1 * b0, out=out[..., 2])
    return out


def rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Body vectors v (..., 3) into the world frame of quat (..., 4): R(q) v."""
    xyz, w = quat[..., :3], quat[..., 3:4]
    t = 2.0 * cross(xyz, v)
    return v + w * t + cross(xyz, t)


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product a ⊗ b of quaternions (..., 4): the rotation b, then a."""
    ax, ay, az, aw = np.moveaxis(np.asarray(a, dtype=np.float64), -1, 0)
    bx, by, bz, bw = np.moveaxis(np.asarray(b, dtype=np.float64), -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def rotate_inverse(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """World vectors v (..., 3) into the body frame of quat (..., 4): R(q)^T v."""
    xyz, w = quat[..., :3], quat[..., 3:4]
    t = 2.0 * cross(xyz, v)
    return v - w * t + cross(xyz, t)


def yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """(...,) yaw [rad] -> (..., 4) quaternion about +z."""
    h = 0.5 * np.asarray(yaw)
    return np.stack([np.zeros_like(h), np.zeros_like(h), np.sin(h), np.cos(h)], axis=-1)
