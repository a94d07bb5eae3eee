"""Actuator models: what torque a joint motor can really give at its current speed.

Applied at every physics substep after the controller stack (which already clipped its
command to the effort limit):

    τ_applied = clip(τ_cmd, τ_min(ω), τ_max(ω))                       (DC-motor curve)
    τ_max(ω) = clip(τ_sat (1 - ω/ω_max), 0, τ_lim)
    τ_min(ω) = clip(τ_sat (-1 - ω/ω_max), -τ_lim, 0)

(Isaac Lab's DCMotor form): a motor gives its saturation torque at standstill, nothing
at its no-load speed ω_max in the direction of motion, and keeps braking torque
available against the motion. Without a curve (``saturation_effort: null``) the effort
limit is a hard cap at every speed. PyBullet's own joint speed clamp (``maxJointVelocity``,
100 rad/s unless set) is one value per robot, not per joint: it is set to the smallest
velocity limit, so no joint passes its own (a joint with a higher limit is held lower).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from a1_softmix import robot
from a1_softmix.errors import ConfigError
from a1_softmix.sim.rotors import ROTOR_CLAMP


@dataclass
class ActuatorConfig:
    """Per leg joint (hip, thigh, calf); the same on all four legs."""

    name: str = "a1_motor"
    effort_limit: list = field(default_factory=lambda: [33.5, 33.5, 33.5])  # τ_lim [N·m]
    velocity_limit: list = field(default_factory=lambda: [21.0, 21.0, 21.0])  # ω_max [rad/s]
    # τ_sat [N·m]: the DC-motor curve's stall torque; null: no curve, a hard cap
    saturation_effort: Optional[list] = field(default_factory=lambda: [33.5, 33.5, 33.5])
    # [kg·m²] reflected rotor inertia of every joint, as geared rotor links (sim/rotors.py);
    # 0: none, as in the URDF
    armature: float = 0.0


def _per_joint(key: str, values) -> np.ndarray:
    v = np.asarray(list(values), dtype=float)
    if v.shape != (robot.JOINTS_PER_LEG,):
        raise ConfigError(f"actuator.{key}={list(values)}: give 3 values (hip, thigh, calf)")
    if not (np.isfinite(v).all() and (v > 0).all()):
        raise ConfigError(f"actuator.{key}={list(values)}: every value must be finite and > 0")
    return np.tile(v, robot.NUM_LEGS)


class Actuator:
    """The motors of ``n`` robots; arrays (12,) in robot joint order."""

    def __init__(self, cfg: ActuatorConfig):
        if not isinstance(cfg.name, str) or not cfg.name:
            raise ConfigError("actuator.name: must be a non-empty string")
        self.name = cfg.name
        self.effort_limit = _per_joint("effort_limit", cfg.effort_limit)  # (12,) [N·m]
        self.velocity_limit = _per_joint("velocity_limit", cfg.velocity_limit)  # (12,) [rad/s]
        sat = cfg.saturation_effort
        self.saturation = None if sat is None else _per_joint("saturation_effort", sat)
        self.armature = float(cfg.armature)
        if not (np.isfinite(self.armature) and self.armature >= 0):
            raise ConfigError(f"actuator.armature={cfg.armature}: must be finite and >= 0 [kg·m²]; 0 is none")

    @property
    def peak_power(self) -> np.ndarray:
        """(12,) [W] the most mechanical power each motor can give: τ_sat ω_max / 4 on the
        curve (at half the no-load speed), τ_lim ω_max for a hard cap."""
        lim, vmax = self.effort_limit, self.velocity_limit
        if self.saturation is None:
            return lim * vmax
        # P(ω) = min(τ_lim, τ_sat (1 - ω/ω_max)) ω peaks at ω_max/2, or where the cap
        # meets the curve if the cap is below τ_sat/2.
        sat = self.saturation
        return np.where(lim >= 0.5 * sat, 0.25 * sat * vmax, lim * vmax * (1.0 - lim / sat))

    @property
    def pybullet_clamp(self) -> float:
        """[rad/s] the one joint speed clamp PyBullet keeps per robot: the smallest limit; with
        rotors, one they pass unclamped (they turn GEAR times as fast as their joints), so the
        motor curve alone then limits the legs."""
        if self.armature > 0:
            return ROTOR_CLAMP
        return float(self.velocity_limit.min())

    def apply(self, tau: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Commanded torque (n, 12) [N·m] at joint speeds dq (n, 12) [rad/s] -> applied torque."""
        if self.saturation is None:
            return tau
        lo, hi = torque_speed_bounds(dq, self.saturation, self.velocity_limit, self.effort_limit)
        return np.clip(tau, lo, hi)

    def power_envelope(self, dq: np.ndarray) -> np.ndarray:
        """(n, 12) [W] the most positive mechanical power each motor can give at speed dq:
        τ_max(ω) ω turning forward, τ_min(ω) ω backward (never below 0)."""
        if self.saturation is None:
            return self.effort_limit * np.abs(dq)
        lo, hi = torque_speed_bounds(dq, self.saturation, self.velocity_limit, self.effort_limit)
        return np.maximum(np.where(dq >= 0.0, hi, lo) * dq, 0.0)

    def summary(self) -> dict:
        """What runs and evaluations record of the motor model."""
        per_leg = slice(0, robot.JOINTS_PER_LEG)
        return {
            "name": self.name,
            "effort_limit": self.effort_limit[per_leg].tolist(),
            "velocity_limit": self.velocity_limit[per_leg].tolist(),
            "saturation_effort": None if self.saturation is None else self.saturation[per_leg].tolist(),
            "armature": self.armature,
        }


def torque_speed_bounds(dq, saturation, velocity_limit, effort_limit):
    """(τ_min, τ_max) [N·m] of a DC motor at speed dq [rad/s]; all arrays broadcast.

    Pure function of the module docstring's curve.
    """
    ratio = dq / velocity_limit
    hi = np.clip(saturation * (1.0 - ratio), 0.0, effort_limit)
    lo = np.clip(saturation * (-1.0 - ratio), -effort_limit, 0.0)
    return lo, hi
