"""Joint position targets by an affine map of the action onto a joint range."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1_softmix import robot
from a1_softmix.control.base import Controller, config_vector, register
from a1_softmix.errors import ConfigError


def affine(action: np.ndarray, low: np.ndarray, high: np.ndarray) -> np.ndarray:
    """Map action in [-1, 1] linearly onto [low, high] (broadcasting)."""
    return low + 0.5 * (action + 1.0) * (high - low)


@register("joint_position")
class JointPositionController(Controller):
    """Action (n, 12) in [-1, 1] -> joint targets q* (n, 12) [rad].

    The paper gives no range. The default box is centred on the standing pose
    (0, 0.9, -1.8), so a zero action stands: hip ±0.8 (its limit), thigh 0.9 ± 1.0,
    calf -1.8 ± 0.9 (about its limits, -2.70 .. -0.92). The thigh's URDF range
    (-1.05 .. 4.19) is not used whole, as beyond ±1 rad the leg folds over the trunk.
    """

    kind = "position"

    @dataclass
    class Params:
        low: list = field(default_factory=lambda: [-0.8, -0.1, -2.7])  # [rad] hip, thigh, calf
        high: list = field(default_factory=lambda: [0.8, 1.9, -0.9])  # [rad]

    def __init__(self, num_envs, params, dt):
        super().__init__(num_envs, params, dt)
        low = config_vector("controller.members.joint_position.low", params.low, robot.JOINTS_PER_LEG)
        high = config_vector("controller.members.joint_position.high", params.high, robot.JOINTS_PER_LEG)
        if np.any(high <= low):
            raise ConfigError(f"controller.members.joint_position: high={high.tolist()} must exceed "
                              f"low={low.tolist()} for hip, thigh and calf [rad]")
        self.low, self.high = np.tile(low, robot.NUM_LEGS), np.tile(high, robot.NUM_LEGS)
        self.q_target = np.tile(robot.DEFAULT_JOINT_POS, (num_envs, 1))

    def process(self, action, state):
        q = affine(action, self.low, self.high)
        self.q_target = np.clip(q, robot.JOINT_LOWER, robot.JOINT_UPPER)

    def output(self, state):
        return self.q_target
