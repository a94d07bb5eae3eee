"""Ground estimate from the robot's own feet, and contact bookkeeping.

The robot knows where its toes were when they last touched the ground; a plane fitted
through those four points gives the ground height under the body and under each
foothold, and the slope the body should follow. World axes; heights of the contact
points (toe centre minus the toe radius) [m].
"""

from __future__ import annotations

import numpy as np


def fit_plane(points: np.ndarray, slope_reg: float = 1e-3) -> np.ndarray:
    """Least-squares plane z = a + b x + c y through each robot's foot points.

    Args:
        points: (n, k, 3) contact points [m], k >= 3 (the four feet's last contacts).
        slope_reg: ridge weight on the slopes b, c [m²]; keeps the fit well posed when
            the points are (nearly) collinear, and pulls it towards level.
    Returns:
        (n, 3) coefficients (a [m], b, c [m/m]).
    """
    # Centre the points so the ridge acts on the slopes only and the height stays exact.
    mean = points.mean(axis=1)  # (n, 3)
    d = points - mean[:, None]
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    sxx = (dx * dx).sum(1) + slope_reg
    syy = (dy * dy).sum(1) + slope_reg
    sxy = (dx * dy).sum(1)
    sxz, syz = (dx * dz).sum(1), (dy * dz).sum(1)
    det = sxx * syy - sxy * sxy  # > 0: the ridge makes the 2 x 2 system positive definite
    b = (syy * sxz - sxy * syz) / det
    c = (sxx * syz - sxy * sxz) / det
    a = mean[:, 2] - b * mean[:, 0] - c * mean[:, 1]
    return np.stack([a, b, c], axis=-1)


def plane_height(coef: np.ndarray, xy: np.ndarray) -> np.ndarray:
    """Plane height [m] at xy.

    Args:
        coef: (n, 3) from ``fit_plane``; xy: (n, ..., 2) [m].
    Returns:
        (n, ...) heights [m].
    """
    shape = (coef.shape[0],) + (1,) * (xy.ndim - 2)
    a, b, c = (coef[:, i].reshape(shape) for i in range(3))
    return a + b * xy[..., 0] + c * xy[..., 1]


def plane_roll_pitch(coef: np.ndarray, yaw: np.ndarray, max_angle: float) -> np.ndarray:
    """Roll and pitch [rad] (Z-Y-X) that lay a body with heading ``yaw`` parallel to
    the plane, each clipped to ±max_angle.

    Uphill ahead is nose up (negative pitch); ground rising to the left is left side
    up (positive roll).

    Args:
        coef: (n, 3) plane; yaw: (n,) [rad]; max_angle [rad].
    Returns:
        (n, 2) roll, pitch [rad].
    """
    c, s = np.cos(yaw), np.sin(yaw)
    ahead = coef[:, 1] * c + coef[:, 2] * s  # slope along the heading [m/m]
    left = -coef[:, 1] * s + coef[:, 2] * c  # slope to the left
    rp = np.stack([np.arctan(left), -np.arctan(ahead)], axis=-1)
    return np.clip(rp, -max_angle, max_angle)


def stance_state(
    scheduled: np.ndarray,
    touched: np.ndarray,
    measured: np.ndarray,
    swing_progress: np.ndarray,
    early_after: float,
) -> np.ndarray:
    """Which feet carry load, from the schedule and the measured foot contact.

    A scheduled stance foot carries load once it has touched the ground during this
    stance (late touchdown: until then it keeps reaching down). A swing foot that hits
    the ground after ``early_after`` of its swing stops swinging and carries load
    (early touchdown). Once touched, a foot counts as loaded until its scheduled
    lift-off, so a brief loss of measured contact does not drop its force.

    Args:
        scheduled: (n, 4) bool scheduled stance.
        touched: (n, 4) bool: this function's previous result.
        measured: (n, 4) bool measured contact (state.foot_contact).
        swing_progress: (n, 4) swing progress in [0, 1] (0 in stance).
        early_after: swing progress after which contact counts as touchdown.
    Returns:
        (n, 4) bool loaded feet (pass back as ``touched`` next time).
    """
    early = ~scheduled & measured & (swing_progress > early_after)
    # Latched through the rest of the swing and the stance; cleared in early swing.
    keep = touched & (scheduled | (swing_progress > early_after))
    return keep | (scheduled & measured) | early
