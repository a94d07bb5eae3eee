"""Direct joint torque: τ = a ⊙ scale, a in [-1, 1]^12."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from a1_softmix import robot
from a1_softmix.control.base import Controller, config_vector, register
from a1_softmix.errors import ConfigError


@register("torque")
class TorqueController(Controller):
    """Action (n, 12) in [-1, 1] -> torque (n, 12) [N·m].

    ``scale`` (per leg: hip, thigh, calf) defaults to the actuator's effort limits
    (``conf/actuator/``: 33.5 N·m on every joint for the A1 motor, 20/55/55 for the URDF's
    caps), so the action box covers exactly the torques the motors allow.
    """

    kind = "torque"

    @dataclass
    class Params:
        scale: Optional[list] = None  # [N·m] per leg joint; null: the actuator's effort limits

    def __init__(self, num_envs, params, dt):
        super().__init__(num_envs, params, dt)
        given = params.scale
        if given is not None:
            given = config_vector("controller.members.torque.scale", given, robot.JOINTS_PER_LEG)
            if np.any(given <= 0):
                raise ConfigError(f"controller.members.torque.scale={given.tolist()}: must be > 0 [N·m], "
                                  "or null for the actuator's effort limits")
        self.scale = None if given is None else np.tile(given, robot.NUM_LEGS)
        self.tau = np.zeros((num_envs, robot.NUM_JOINTS))

    def process(self, action, state):
        self.tau = action * (self.tau_limits if self.scale is None else self.scale)

    def output(self, state):
        return self.tau
