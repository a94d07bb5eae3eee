"""Inverse kinematics: action -> foot targets (Table II box) -> joint targets."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1_softmix import kinematics, robot
from a1_softmix.control.base import Controller, config_vector, register
from a1_softmix.control.joint_position import affine
from a1_softmix.errors import ConfigError


def paper_to_hip_frame(p: np.ndarray) -> np.ndarray:
    """(..., 3) in the paper's leg frame (x right, y down, z forward) -> hip frame
    (x forward, y left, z up)."""
    return np.stack([p[..., 2], -p[..., 0], -p[..., 1]], axis=-1)


@register("ik")
class IKController(Controller):
    """Action (n, 12) in [-1, 1] -> per-leg foot target -> q* (n, 12) [rad].

    Each leg's 3 actions map affinely onto the paper's Table II box, given in the
    paper's leg frame: x (right) in [-0.3, 0.3], y (down) in [0.15, 0.35], z (forward)
    in [-0.3, 0.3] m, relative to the hip joint. ``kinematics.leg_ik`` (the paper's
    remap and closed form, corrected and total) turns it into joint targets.
    """

    kind = "position"

    @dataclass
    class Params:
        low: list = field(default_factory=lambda: [-0.3, 0.15, -0.3])  # [m] x, y, z paper frame
        high: list = field(default_factory=lambda: [0.3, 0.35, 0.3])  # [m]

    def __init__(self, num_envs, params, dt):
        super().__init__(num_envs, params, dt)
        self.low = config_vector("controller.members.ik.low", params.low, 3)
        self.high = config_vector("controller.members.ik.high", params.high, 3)
        if np.any(self.high <= self.low):
            raise ConfigError(f"controller.members.ik: high={self.high.tolist()} must exceed "
                              f"low={self.low.tolist()} in x, y and z [m]")
        self.q_target = np.tile(robot.DEFAULT_JOINT_POS, (num_envs, 1))

    def foot_targets(self, action: np.ndarray) -> np.ndarray:
        """(n, 12) actions -> (n, 4, 3) toe targets [m] in the hip frames."""
        a = action.reshape(-1, robot.NUM_LEGS, 3)
        return paper_to_hip_frame(affine(a, self.low, self.high))

    def process(self, action, state):
        self.q_target = kinematics.leg_ik(self.foot_targets(action))

    def output(self, state):
        return self.q_target
