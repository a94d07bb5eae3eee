"""Direct joint torque: τ = a ⊙ scale, a in [-1, 1]^12."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1_softmix import robot
from a1_softmix.control.base import Controller, register


@register("torque")
class TorqueController(Controller):
    """Action (n, 12) in [-1, 1] -> torque (n, 12) [N·m].

    ``scale`` (per leg: hip, thigh, calf) defaults to the URDF's effort limits
    (20, 55, 55 N·m), so the action box covers exactly the torques the motors allow.
    """

    kind = "torque"

    @dataclass
    class Params:
        scale: list = field(default_factory=lambda: [20.0, 55.0, 55.0])  # [N·m] per leg joint

    def __init__(self, num_envs, params, dt):
        super().__init__(num_envs, params, dt)
        self.scale = np.tile(np.asarray(params.scale, dtype=float), robot.NUM_LEGS)
        self.tau = np.zeros((num_envs, robot.NUM_JOINTS))

    def process(self, action, state):
        self.tau = action * self.scale

    def output(self, state):
        return self.tau
