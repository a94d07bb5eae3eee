"""The controller protocol and the registry every controller joins.

A controller owns a slice of the policy action. ``process`` runs once per policy step
(map the action to targets, solve IK or an MPC); ``output`` runs at every physics
substep and returns either joint-position targets (kind ``position``, rad) or joint
torques (kind ``torque``, N·m), shape (n, 12). Position outputs are turned into torque
by the stack's PD converter.

Adding a controller: write a module with a class decorated by ``@register("name")``
and a ``Params`` dataclass (its defaults are the only ones written), import it in
``control/registry.py``, and list it in a YAML file under conf/controller/. A YAML that
should record every parameter in the run's config composes the defaults in with
``- /controller_params/<name>@members.<name>`` (as mpc.yaml does).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from a1_softmix import robot
from a1_softmix.errors import ConfigError
from a1_softmix.sim.state import RobotState

KINDS = ("position", "torque")


def config_vector(key: str, value, n: int) -> np.ndarray:
    """`value` as n finite floats; ConfigError naming `key` otherwise (before any robot is built)."""
    try:
        v = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}={value}: give {n} numbers") from None
    if v.shape != (n,) or not np.all(np.isfinite(v)):
        raise ConfigError(f"{key}={np.asarray(value).tolist()}: give {n} finite numbers")
    return v

_REGISTRY: dict[str, type["Controller"]] = {}


def register(name: str):
    """Class decorator: make a controller constructible by ``name`` from config."""

    def deco(cls):
        if name in _REGISTRY:
            raise ValueError(f"controller type {name!r} registered twice")
        cls.type_name = name
        _REGISTRY[name] = cls
        return cls

    return deco


def registered() -> dict[str, type["Controller"]]:
    from a1_softmix.control import registry  # noqa: F401  (imports every controller)

    return dict(_REGISTRY)


class Controller:
    """Base class; subclasses set ``kind`` and ``Params`` and override the hooks."""

    kind: ClassVar[str]
    type_name: ClassVar[str]
    needs_base_state: ClassVar[bool] = False  # refresh base/contact state every substep
    action_dim: ClassVar[int] = 12  # policy outputs it consumes (a class fact: stack_layout reads it)
    metric_names: ClassVar[tuple[str, ...]] = ()  # the keys of ``metrics()``, in order

    @dataclass
    class Params:
        pass

    def __init__(self, num_envs: int, params: Any, dt: float):
        self.num_envs = num_envs
        self.params = params
        self.dt = dt  # physics time step [s]
        self.tau_limits = robot.TORQUE_LIMITS  # (12,) [N·m]; the stack sets the actuator's

    def reset(self, ids: np.ndarray, state: RobotState) -> None:
        """Robots ``ids`` start a new episode."""

    def process(self, action: np.ndarray, state: RobotState) -> None:
        """Once per policy step. action: (n, action_dim), already clipped to [-1, 1]."""
        raise NotImplementedError

    def output(self, state: RobotState) -> np.ndarray:
        """Every substep: (n, 12) joint targets [rad] or torques [N·m], by ``kind``."""
        raise NotImplementedError

    def metrics(self) -> dict[str, float]:
        """Counters for evaluation (e.g. QP fallbacks), keyed by ``metric_names``; summed over robots."""
        return {}
