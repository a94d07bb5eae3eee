"""A task = weighted reward terms + a command distribution + termination rules."""

from __future__ import annotations

import inspect
from dataclasses import dataclass, field

import numpy as np

from a1_softmix.errors import ConfigError
from a1_softmix.tasks.rewards import TERMS, RewardInputs

COMMAND_KEYS = ("vx", "vy", "wz")


@dataclass
class TaskConfig:
    name: str = "velocity"
    # U(lo, hi) per command component: vx, vy [m/s], wz [rad/s]
    commands: dict = field(default_factory=lambda: {"vx": [0.3, 1.6], "vy": [-0.5, 0.5], "wz": [-0.5, 0.5]})
    rewards: dict = field(default_factory=dict)  # term -> {weight, **params}
    clip_at_zero: bool = False  # r = max(0, r') (the dash task)
    episode_s: float = 20.0  # episode length [s]
    max_tilt_deg: float = 90.0  # terminate when the trunk's z axis tilts further [deg]


class Task:
    """Evaluates the configured reward; checks every term and parameter on build."""

    def __init__(self, cfg: TaskConfig):
        self.cfg = cfg
        self.terms: list[tuple[str, float, callable, dict]] = []
        for name, spec in (cfg.rewards or {}).items():
            if name not in TERMS:
                raise ConfigError(f"task.rewards.{name}: unknown reward term; allowed: {', '.join(TERMS)}")
            spec = dict(spec)
            if "weight" not in spec:
                raise ConfigError(f"task.rewards.{name}.weight: missing")
            weight = float(spec.pop("weight"))
            fn = TERMS[name]
            allowed = [p for p in inspect.signature(fn).parameters if p != "x"]
            if sorted(spec) != sorted(allowed):
                raise ConfigError(f"task.rewards.{name}: parameters {sorted(spec)} given; needs {allowed}")
            self.terms.append((name, weight, fn, spec))
        unknown = sorted(set(cfg.commands or {}) - set(COMMAND_KEYS))
        if unknown:
            raise ConfigError(f"task.commands.{unknown[0]}: unknown command; allowed: {', '.join(COMMAND_KEYS)}")
        lo, hi = [], []
        for key in COMMAND_KEYS:
            r = (cfg.commands or {}).get(key, [0.0, 0.0])
            if len(r) != 2 or r[0] > r[1]:
                raise ConfigError(f"task.commands.{key}={list(r)}: must be [low, high] with low <= high")
            lo.append(r[0])
            hi.append(r[1])
        self.cmd_low, self.cmd_high = np.array(lo), np.array(hi)
        if not self.terms:
            raise ConfigError(f"task.rewards: list at least one term; allowed: {', '.join(TERMS)}")

        if not cfg.episode_s > 0:
            raise ConfigError(f"task.episode_s={cfg.episode_s}: must be > 0 [s]")
        if not 0 < cfg.max_tilt_deg <= 180:
            raise ConfigError(f"task.max_tilt_deg={cfg.max_tilt_deg}: must be in (0, 180] [deg]")
        self.cos_tilt = np.cos(np.deg2rad(cfg.max_tilt_deg))

    @property
    def term_names(self) -> list[str]:
        return [t[0] for t in self.terms]

    def sample_command(self, rng: np.random.Generator) -> np.ndarray:
        """(3,) command from the robot's own stream."""
        return rng.uniform(self.cmd_low, self.cmd_high)

    def reward(self, x: RewardInputs) -> tuple[np.ndarray, np.ndarray]:
        """Per-step reward (n,) and the weighted terms (n, T), before the dt factor."""
        parts = np.stack([w * fn(x, **p) for _, w, fn, p in self.terms], axis=1)
        r = parts.sum(axis=1)
        if self.cfg.clip_at_zero:
            r = np.maximum(r, 0.0)
        return r, parts

    def terminated(self, trunk_contact: np.ndarray, up_z: np.ndarray) -> np.ndarray:
        """(n,) bool: the trunk touches the ground or the body tilts past max_tilt_deg."""
        return trunk_contact | (up_z < self.cos_tilt)
