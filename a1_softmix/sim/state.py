"""The state one batch of robots reports to controllers, tasks and observations."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FOOT_CONTACT_N = 1.0  # a toe pushing on the ground with more than this is in contact [N]


@dataclass
class RobotState:
    """State of ``n`` robots, numpy float64, world frame unless noted.

    Joint fields are refreshed at every physics substep; base and contact fields once
    per policy step, or every substep when a controller sets ``needs_base_state``.
    """

    q: np.ndarray  # (n, 12) joint angles [rad], robot joint order
    dq: np.ndarray  # (n, 12) joint velocities [rad/s]
    base_pos: np.ndarray  # (n, 3) trunk centre of mass [m]
    base_quat: np.ndarray  # (n, 4) trunk orientation, (x, y, z, w)
    base_lin_vel: np.ndarray  # (n, 3) COM linear velocity [m/s], world axes
    base_ang_vel: np.ndarray  # (n, 3) angular velocity [rad/s], world axes
    foot_force: np.ndarray  # (n, 4, 3) ground reaction force on each toe [N], world axes
    command: np.ndarray  # (n, 3) task command (vx [m/s], vy [m/s], wz [rad/s]), body frame
    time: np.ndarray  # (n,) time since the episode started [s]
    tau: np.ndarray = field(default=None)  # (n, 12) last applied torque [N·m]

    @classmethod
    def zeros(cls, n: int) -> "RobotState":
        quat = np.zeros((n, 4))
        quat[:, 3] = 1.0
        return cls(
            q=np.zeros((n, 12)),
            dq=np.zeros((n, 12)),
            base_pos=np.zeros((n, 3)),
            base_quat=quat,
            base_lin_vel=np.zeros((n, 3)),
            base_ang_vel=np.zeros((n, 3)),
            foot_force=np.zeros((n, 4, 3)),
            command=np.zeros((n, 3)),
            time=np.zeros(n),
            tau=np.zeros((n, 12)),
        )

    @property
    def foot_contact(self) -> np.ndarray:
        """(n, 4) bool: the toe pushes on the ground with more than FOOT_CONTACT_N."""
        return np.linalg.norm(self.foot_force, axis=-1) > FOOT_CONTACT_N
