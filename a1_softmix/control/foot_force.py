"""Foot-force control: the policy names a ground reaction force per toe, τ_leg = -J_leg(q)ᵀ f_leg.

The convex MPC's stance law (control/mpc/swing.stance_torques) without its QP: where the MPC
solves for the forces, the policy gives them. A torque-kind member, so the proposed mix blends
it with the direct torques and PD(q*) by learned weights.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1_softmix import robot
from a1_softmix.control.base import Controller, config_vector, register
from a1_softmix.control.mpc.swing import stance_torques
from a1_softmix.errors import ConfigError


@register("foot_force")
class FootForceController(Controller):
    """Action (n, 12) in [-1, 1] -> per leg a ground reaction force f (trunk axes: x forward,
    y left, z up) [N] -> torque (n, 12) [N·m], recomputed at every substep from the joint
    angles there (the Jacobian moves with the leg).

    f_x = a_x · scale_x and f_y = a_y · scale_y. f_z is piecewise linear in a_z, so the ground
    only pushes: 0 at a_z = -1, ``support`` at a_z = 0, scale_z at a_z = 1. The zero action is
    neutral, as the other members' are (the standing pose, no torque): each foot carries a quarter
    of the robot's weight (support None: mass() · GRAVITY / 4 from the URDF, 30.6 N). Scale
    defaults: the MPC's bounds on a stance foot (conf: controller.members.mpc, fz_max 200 N,
    friction pyramid μ 0.6): 120, 120, 200 N.
    """

    kind = "torque"

    @dataclass
    class Params:
        scale: list = field(default_factory=lambda: [120.0, 120.0, 200.0])  # [N] x, y, z (trunk axes)
        support: float | None = None  # [N] f_z of the zero action; None: a quarter of the weight

    def __init__(self, num_envs, params, dt):
        super().__init__(num_envs, params, dt)
        self.scale = config_vector("controller.members.foot_force.scale", params.scale, 3)
        if np.any(self.scale <= 0):
            raise ConfigError(f"controller.members.foot_force.scale={self.scale.tolist()}: must be > 0 [N]")
        self.support = robot.mass() * robot.GRAVITY / robot.NUM_LEGS if params.support is None else params.support
        if not 0.0 < self.support < self.scale[2]:
            raise ConfigError(f"controller.members.foot_force.support={self.support}: must lie in (0, scale z ="
                              f" {self.scale[2]:g}) [N]")
        self.force = np.zeros((num_envs, robot.NUM_LEGS, 3))

    def forces(self, action: np.ndarray) -> np.ndarray:
        """(n, 12) actions -> (n, 4, 3) ground reaction forces on the toes [N], trunk axes."""
        a = action.reshape(-1, robot.NUM_LEGS, 3)
        az = a[..., 2:]
        fz = np.where(az <= 0.0, (az + 1.0) * self.support, self.support + az * (self.scale[2] - self.support))
        return np.concatenate([a[..., :2] * self.scale[:2], fz], axis=-1)

    def process(self, action, state):
        self.force = self.forces(action)

    def output(self, state):
        return stance_torques(state.q, self.force)
