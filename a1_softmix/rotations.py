"""Vectorised quaternion helpers (PyBullet order x, y, z, w)."""

from __future__ import annotations

import numpy as np


def rotate_inverse(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """World vectors v (..., 3) into the body frame of quat (..., 4): R(q)^T v."""
    xyz, w = quat[..., :3], quat[..., 3:4]
    t = 2.0 * np.cross(xyz, v)
    return v - w * t + np.cross(xyz, t)


def rotate(quat: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Body vectors v (..., 3) into the world frame: R(q) v."""
    xyz, w = quat[..., :3], quat[..., 3:4]
    t = 2.0 * np.cross(xyz, v)
    return v + w * t + np.cross(xyz, t)


def yaw_quat(yaw: np.ndarray) -> np.ndarray:
    """(...,) yaw [rad] -> (..., 4) quaternion about +z."""
    h = 0.5 * np.asarray(yaw)
    return np.stack([np.zeros_like(h), np.zeros_like(h), np.sin(h), np.cos(h)], axis=-1)
