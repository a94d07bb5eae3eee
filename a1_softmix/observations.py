"""Observation terms (the paper's Table I): pure functions, layout derived from them.

Each term maps ``ObsInputs`` to (n, d). Frames and scales:
  base_lin_vel       (3)  body frame [m/s] × 2.0
  base_ang_vel       (3)  body frame [rad/s] × 0.25
  projected_gravity  (3)  unit gravity vector in the body frame
  command            (3)  (vx, vy [m/s]) × 2.0, wz [rad/s] × 0.25; zero on the dash task
  joint_pos_history  (48) q - q_default [rad] at the last 4 policy steps, newest first
  joint_vel          (12) [rad/s] × 0.05
  foot_contact_force (12) per toe, body frame, divided by the robot's weight (m g)
The scales keep every entry near [-1, 1]; rsl-rl's observation normaliser is on too.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from a1_softmix import robot
from a1_softmix.rotations import rotate_inverse

ROBOT_WEIGHT = robot.mass() * robot.GRAVITY  # [N], total URDF mass × g
HISTORY = 4  # joint-position history length (policy steps)


@dataclass
class ObsInputs:
    base_quat: np.ndarray  # (n, 4)
    lin_vel_w: np.ndarray  # (n, 3) [m/s] world
    ang_vel_w: np.ndarray  # (n, 3) [rad/s] world
    command: np.ndarray  # (n, 3)
    q_hist: np.ndarray  # (n, HISTORY, 12) [rad], newest first
    dq: np.ndarray  # (n, 12) [rad/s]
    foot_force_w: np.ndarray  # (n, 4, 3) [N] world


def base_lin_vel(x: ObsInputs) -> np.ndarray:
    return 2.0 * rotate_inverse(x.base_quat, x.lin_vel_w)


def base_ang_vel(x: ObsInputs) -> np.ndarray:
    return 0.25 * rotate_inverse(x.base_quat, x.ang_vel_w)


def projected_gravity(x: ObsInputs) -> np.ndarray:
    g = np.broadcast_to([0.0, 0.0, -1.0], x.lin_vel_w.shape)
    return rotate_inverse(x.base_quat, g)


def command(x: ObsInputs) -> np.ndarray:
    return x.command * np.array([2.0, 2.0, 0.25])


def joint_pos_history(x: ObsInputs) -> np.ndarray:
    return (x.q_hist - robot.DEFAULT_JOINT_POS).reshape(len(x.q_hist), -1)


def joint_vel(x: ObsInputs) -> np.ndarray:
    return 0.05 * x.dq


def foot_contact_force(x: ObsInputs) -> np.ndarray:
    q = np.repeat(x.base_quat[:, None, :], robot.NUM_LEGS, axis=1)
    return (rotate_inverse(q, x.foot_force_w) / ROBOT_WEIGHT).reshape(len(x.dq), -1)


TERMS = (base_lin_vel, base_ang_vel, projected_gravity, command, joint_pos_history, joint_vel, foot_contact_force)


def _zeros(n: int) -> ObsInputs:
    quat = np.zeros((n, 4))
    quat[:, 3] = 1.0
    return ObsInputs(quat, np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)),
                     np.zeros((n, HISTORY, 12)), np.zeros((n, 12)), np.zeros((n, 4, 3)))


def layout() -> dict[str, slice]:
    """Term name -> slice of the observation vector, derived by evaluating each term."""
    out, start, probe = {}, 0, _zeros(1)
    for term in TERMS:
        d = term(probe).shape[1]
        out[term.__name__] = slice(start, start + d)
        start += d
    return out


OBS_DIM = sum(s.stop - s.start for s in layout().values())


OBS_CLIP = 100.0  # scaled entries are O(1); anything past this is a broken state


def compute(x: ObsInputs) -> np.ndarray:
    """(n, OBS_DIM) float32 observation; NaN -> 0, everything clipped to ±OBS_CLIP."""
    obs = np.concatenate([term(x) for term in TERMS], axis=1)
    obs = np.nan_to_num(obs, nan=0.0, posinf=OBS_CLIP, neginf=-OBS_CLIP)
    return np.clip(obs, -OBS_CLIP, OBS_CLIP).astype(np.float32)
