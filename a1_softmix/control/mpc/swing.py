"""Swing legs: Raibert footholds, a smooth swing curve, joint PD on its IK.

World axes throughout unless noted; positions are toe-sphere centres [m].
"""

from __future__ import annotations

import numpy as np

from a1_softmix import kinematics, robot


def raibert_foothold(
    hip_xy: np.ndarray,
    vel_xy: np.ndarray,
    cmd_vel_xy: np.ndarray,
    cmd_yaw_rate: np.ndarray,
    stance: np.ndarray,
    gain: float,
    height: float,
) -> np.ndarray:
    """Horizontal foothold relative to the hip at touchdown (Raibert's heuristic).

    Neutral point half a stance ahead of the hip, plus velocity feedback (step further
    in the direction the body moves faster than commanded, which decelerates it), plus
    the centrifugal term for turning.

    Args:
        hip_xy: (n, 4, 2) hip position at touchdown, relative to the COM [m].
        vel_xy: (n, 2) measured COM velocity [m/s]; cmd_vel_xy: (n, 2) commanded [m/s].
        cmd_yaw_rate: (n,) commanded yaw rate [rad/s].
        stance: (n,) stance duration [s]. gain: feedback gain [s]. height: COM height [m].
    Returns:
        (n, 4, 2) foothold relative to the COM at touchdown [m].
    """
    neutral = vel_xy * stance[:, None] / 2.0
    feedback = gain * (vel_xy - cmd_vel_xy)
    # v x ω (z): the centripetal step for a turning body.
    turn = 0.5 * np.sqrt(height / robot.GRAVITY) * np.stack(
        [vel_xy[:, 1] * cmd_yaw_rate, -vel_xy[:, 0] * cmd_yaw_rate], axis=-1
    )
    return hip_xy + (neutral + feedback + turn)[:, None, :]


def _quintic(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Smoothstep 10s³-15s⁴+6s⁵ and its derivative: 0→1 with zero end velocity."""
    return s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2


def swing_curve(
    start: np.ndarray, end: np.ndarray, progress: np.ndarray, apex: float
) -> tuple[np.ndarray, np.ndarray]:
    """Foot position on the swing curve and its derivative in progress.

    Horizontal motion follows a quintic smoothstep from ``start`` to ``end``; height
    is that blend plus a bump 64 s³(1-s)³ · apex, so the foot leaves and lands
    vertically with zero velocity and is ``apex`` above the mean of the start and end
    heights at mid-swing.

    Args:
        start, end: (..., 3) lift-off and touchdown points [m].
        progress: (...) swing progress s in [0, 1].
        apex: clearance at mid-swing [m], scalar or (...).
    Returns:
        position (..., 3) [m] and d position / d s (..., 3) [m].
    """
    s = np.clip(progress, 0.0, 1.0)[..., None]
    blend, dblend = _quintic(s)
    pos = start + (end - start) * blend
    vel = (end - start) * dblend
    bump = 64.0 * s**3 * (1 - s) ** 3
    dbump = 192.0 * s * s * (1 - s) ** 2 * (1 - 2 * s)
    apex = np.asarray(apex, dtype=np.float64)[..., None]
    pos[..., 2:] += apex * bump
    vel[..., 2:] += apex * dbump
    return pos, vel


def limit_drop(target: np.ndarray, toe: np.ndarray, max_drop: float) -> np.ndarray:
    """Toe targets (..., 3) [m] raised to at most ``max_drop`` [m] below the toes
    (..., 3) [m] (world z up); x, y and targets above are unchanged."""
    out = target.copy()
    out[..., 2] = np.maximum(target[..., 2], toe[..., 2] - max_drop)
    return out


def joint_pd(
    q: np.ndarray,
    dq: np.ndarray,
    foot_hip: np.ndarray,
    foot_vel_hip: np.ndarray,
    kp: np.ndarray,
    kd: np.ndarray,
) -> np.ndarray:
    """Joint torques that track a toe target through IK.

    Args:
        q, dq: (n, 12) joint angles [rad] and velocities [rad/s].
        foot_hip: (n, 4, 3) toe targets in the hip frames [m].
        foot_vel_hip: (n, 4, 3) toe target velocities in trunk axes [m/s]; mapped to
            joint velocity targets through the Jacobian's inverse (at the target).
        kp: (12,) [N·m/rad]; kd: (12,) [N·m·s/rad].
    Returns:
        (n, 12) torques [N·m].
    """
    q_des = kinematics.leg_ik(foot_hip)
    J = kinematics.leg_jacobian(q_des)  # (n, 4, 3, 3)
    # Near singular poses the inverse explodes: solve a damped least-squares system.
    JT = np.swapaxes(J, -1, -2)
    damp = 1e-4 * np.eye(3)
    dq_des = np.linalg.solve(JT @ J + damp, (JT @ foot_vel_hip[..., None]))[..., 0]
    dq_des = dq_des.reshape(q.shape)
    return kp * (q_des - q) + kd * (dq_des - dq)


def stance_torques(q: np.ndarray, force_trunk: np.ndarray) -> np.ndarray:
    """Joint torques that make each toe push a ground reaction force.

    The ground pushes the robot with ``f``; the leg must push the ground with ``-f``,
    so by virtual work τ = -Jᵀ f.

    Args:
        q: (n, 12) joint angles [rad].
        force_trunk: (n, 4, 3) ground reaction force on each toe, trunk axes [N].
    Returns:
        (n, 12) torques [N·m].
    """
    J = kinematics.leg_jacobian(q)  # (n, 4, 3, 3)
    tau = -np.einsum("nlij,nli->nlj", J, force_trunk)
    return tau.reshape(q.shape)
