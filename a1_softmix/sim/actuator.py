"""Actuator models: what torque a joint motor can really give at its current speed.

Applied at every physics substep after the controller stack (which already clipped its
command to the effort limit):

    τ_applied = clip(τ_cmd, τ_min(ω), τ_max(ω))                       (DC-motor curve)
    τ_max(ω) = clip(τ_sat (1 - ω/ω_max), 0, τ_lim)
    τ_min(ω) = clip(τ_sat (-1 - ω/ω_max), -τ_lim, 0)

(Isaac Lab's DCMotor form): a motor gives its saturation torque at standstill, nothing
at its no-load speed ω_max in the direction of motion, and keeps braking torque
available against the motion. Without a curve (``saturation_effort: null``) the effort
limit is a hard cap at every speed.

Two options make the curve a DC motor's physics (conf/actuator/a1_dc_motor.yaml):
- ``braking``: the curve goes on past the no-load speed, τ_max = τ_sat (1 - ω/ω_max) < 0
  there (the back-EMF exceeds the drive voltage and the current reverses), instead of
  stopping at 0;
- ``curve_speed: end``: on the sloped part of the curve the motor is a constant torque
  ±τ_sat plus a back-EMF damping b = τ_sat/ω_max that the engine integrates implicitly
  over the substep, so the torque is on the curve at the speed the joint ends the substep
  with; ``start`` (the a1_motor option) takes the curve at the substep's start speed.

Each engine holds every joint at ``joint_speed_clamp`` (PyBullet natively, MuJoCo by
emulation): the smallest velocity limit without rotor inertia, as PyBullet's one
maxJointVelocity per robot did for the tables; with rotor inertia only a safety bound.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

import numpy as np

from a1_softmix import robot
from a1_softmix.errors import ConfigError


@dataclass
class ActuatorConfig:
    """Per leg joint (hip, thigh, calf); the same on all four legs."""

    name: str = "a1_motor"
    effort_limit: list = field(default_factory=lambda: [33.5, 33.5, 33.5])  # τ_lim [N·m]
    velocity_limit: list = field(default_factory=lambda: [21.0, 21.0, 21.0])  # ω_max [rad/s]
    # τ_sat [N·m]: the DC-motor curve's stall torque; null: no curve, a hard cap
    saturation_effort: Optional[list] = field(default_factory=lambda: [33.5, 33.5, 33.5])
    # [kg·m²] reflected rotor inertia of every joint (MuJoCo's joint armature, PyBullet's geared
    # rotor links); 0: none, as in the URDF
    armature: float = 0.0
    braking: bool = False  # the curve goes on past the no-load speed (module docstring)
    curve_speed: str = "start"  # start | end: the speed the curve is taken at (module docstring)
    # [rad/s] every engine's joint speed clamp; null: derived (module docstring)
    joint_speed_clamp: Optional[float] = None


CURVE_SPEEDS = ("start", "end")
# A bound far above any A1 motor's no-load speed (PyBullet's default maxJointVelocity): the
# clamp of a model with rotor inertia, where the motor curve, not a clamp, limits the legs.
SAFETY_JOINT_SPEED = 100.0  # [rad/s]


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
        self.braking = bool(getattr(cfg, "braking", False))
        self.curve_speed = getattr(cfg, "curve_speed", "start")
        if self.curve_speed not in CURVE_SPEEDS:
            raise ConfigError(f"actuator.curve_speed={self.curve_speed}: allowed values are {', '.join(CURVE_SPEEDS)}")
        if self.curve_speed == "end" and self.saturation is None:
            raise ConfigError("actuator.curve_speed=end: needs a curve (actuator.saturation_effort)")
        clamp = getattr(cfg, "joint_speed_clamp", None)
        if clamp is not None and not (np.isfinite(clamp) and clamp > self.velocity_limit.max()):
            raise ConfigError(f"actuator.joint_speed_clamp={clamp}: must be null or a finite speed [rad/s] "
                              f"above every velocity_limit ({self.velocity_limit.max()})")
        if clamp is None:
            clamp = SAFETY_JOINT_SPEED if self.armature > 0 else float(self.velocity_limit.min())
        self.joint_speed_clamp = float(clamp)

    @property
    def back_emf(self) -> bool:
        """Whether ``drive`` hands the engine a damping to integrate (curve_speed end)."""
        return self.curve_speed == "end"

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

    def _bounds(self, dq):
        return torque_speed_bounds(dq, self.saturation, self.velocity_limit, self.effort_limit, self.braking)

    def apply(self, tau: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Commanded torque (n, 12) [N·m] at joint speeds dq (n, 12) [rad/s] -> applied torque."""
        if self.saturation is None:
            return tau
        lo, hi = self._bounds(dq)
        return np.clip(tau, lo, hi)

    def drive(self, tau: np.ndarray, dq: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """What the engine applies over one substep for commanded torque tau (n, 12) [N·m] at
        start speeds dq (n, 12) [rad/s]: (torque (n, 12) [N·m], damping (n, 12) [N·m·s/rad] or
        None). The joint's torque over the substep is torque - damping · ω_end."""
        if not self.back_emf:
            return self.apply(tau, dq), None
        sat, vmax, lim = self.saturation, self.velocity_limit, self.effort_limit
        lo, hi = self._bounds(dq)
        b = sat / vmax  # back-EMF damping [N·m·s/rad]
        # on the sloped part of a bound (not on the effort cap, nor on its floor: 0 without
        # braking, -τ_lim past twice the no-load speed with it), the bound is ±τ_sat - b ω
        floor = -lim if self.braking else 0.0
        up = (tau >= hi) & (hi < lim) & (hi > floor)
        down = (tau <= lo) & (lo > -lim) & (lo < -floor)
        torque = np.where(up, sat, np.where(down, -sat, np.clip(tau, lo, hi)))
        damping = np.where(up | down, b, 0.0)
        return torque, damping

    def applied(self, torque: np.ndarray, damping: np.ndarray | None, dq: np.ndarray) -> np.ndarray:
        """(n, 12) [N·m] the torque the joints felt over the substep, given ``drive``'s output
        and the speeds dq (n, 12) the engine took the damping at (World.damping_speeds: the
        substep's end where it integrates damping implicitly, a prediction of it where
        explicitly)."""
        return torque if damping is None else torque - damping * dq

    def power_envelope(self, dq: np.ndarray) -> np.ndarray:
        """(n, 12) [W] the most positive mechanical power each motor can give at speed dq:
        τ_max(ω) ω turning forward, τ_min(ω) ω backward (never below 0)."""
        if self.saturation is None:
            return self.effort_limit * np.abs(dq)
        lo, hi = self._bounds(dq)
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
            "braking": self.braking,
            "curve_speed": self.curve_speed,
            "joint_speed_clamp": self.joint_speed_clamp,
        }


def torque_speed_bounds(dq, saturation, velocity_limit, effort_limit, braking: bool = False):
    """(τ_min, τ_max) [N·m] of a DC motor at speed dq [rad/s]; all arrays broadcast.

    Pure function of the module docstring's curve; with ``braking`` the bounds go on past
    the no-load speed (down to the effort limit) instead of stopping at 0.
    """
    ratio = dq / velocity_limit
    floor = -effort_limit if braking else 0.0
    hi = np.clip(saturation * (1.0 - ratio), floor, effort_limit)
    lo = np.clip(saturation * (-1.0 - ratio), -effort_limit, -floor)
    return lo, hi
