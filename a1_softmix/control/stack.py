"""The controller stack: split the action, run the controllers, mix by kind, PD, clip.

Members are grouped by the kind they output. Within the position group the joint
targets are blended, then the PD converter turns them into a torque that joins the
torque group as one more member, and the torque group is blended:

    q*  = Σ_i w_i q_i                       (position members: joint_position, ik, ...)
    τ   = Σ_j w_j τ_j + w_pd · PD(q*)       (torque members: torque, mpc, ...)
    PD(q*) = Kp (q* - q) - Kd q̇, at every physics substep; τ clipped to the limits once.

``mix: soft`` (the paper's proposed mix): a group of K members gets K-1 logits per
weight slot from the policy, and w = softmax([logits, 0]); for K = 2 this is
w_first = sigmoid(logit), i.e. the paper's w_pos and w_tau. ``mix: sum`` sets every
weight to 1 (the hybrid baseline: τ = PD(q_joint) + τ_direct). Granularity sets the
weight slots: one per robot, per leg or per joint.
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from a1_softmix import robot
from a1_softmix.control.base import Controller, registered
from a1_softmix.errors import ConfigError
from a1_softmix.sim.state import RobotState

MIXES = ("soft", "sum")
GRANULARITY_SLOTS = {"robot": 1, "leg": robot.NUM_LEGS, "joint": robot.NUM_JOINTS}
# Kind -> converter to torque. A member of any other kind cannot reach the motors.
CONVERTERS = ("position",)
# Evaluation-time ablations: name -> kinds whose members are switched off.
ABLATIONS = {"none": (), "no_torque": ("torque",)}
LOGIT_CLIP = 10.0  # sigmoid(10) = 0.99995


@dataclass
class PDGains:
    kp: float = 55.0  # [N·m/rad]
    kd: float = 2.0  # [N·m·s/rad]


@dataclass
class StackConfig:
    name: str = "joint_pd"
    mix: str = "soft"
    granularity: str = "robot"
    trainable: bool = True  # false: evaluated only (the MPC)
    pd: PDGains = field(default_factory=PDGains)
    # Empty by default: Hydra merges YAML dicts into the schema's, so a default member
    # here would join every controller.
    members: dict = field(default_factory=dict)


def _softmax_anchored(logits: np.ndarray) -> np.ndarray:
    """(n, K-1, S) logits -> (n, K, S) weights: softmax over [logits, 0] along axis 1."""
    n, _, s = logits.shape
    z = np.concatenate([logits, np.zeros((n, 1, s))], axis=1)
    z = z - z.max(axis=1, keepdims=True)
    e = np.exp(z)
    return e / e.sum(axis=1, keepdims=True)


class _Group:
    """Members of one kind with their weights (n, K, 12) after ``set_weights``."""

    def __init__(self, names: list[str], num_envs: int, mix: str, slots: int):
        self.names = names
        self.k = len(names)
        self.mix = mix
        self.slots = slots
        self.num_logits = (self.k - 1) * slots if mix == "soft" else 0
        self.active = np.ones(self.k)  # ablation mask
        self.weights = np.ones((num_envs, self.k, robot.NUM_JOINTS)) / (self.k if mix == "soft" else 1)

    def set_weights(self, logits: np.ndarray) -> None:
        """logits: (n, num_logits)."""
        n = logits.shape[0]
        if self.mix == "sum":
            w = np.ones((n, self.k, self.slots))
        else:
            w = _softmax_anchored(logits.reshape(n, self.k - 1, self.slots))
        w = w * self.active[None, :, None]
        if self.mix == "soft":  # renormalise over the members left on
            w = w / np.maximum(w.sum(axis=1, keepdims=True), 1e-12)
        self.weights = np.repeat(w, robot.NUM_JOINTS // self.slots, axis=2)

    def blend(self, outputs: list[np.ndarray]) -> np.ndarray:
        acc = self.weights[:, 0] * outputs[0]
        for i in range(1, self.k):
            acc = acc + self.weights[:, i] * outputs[i]
        return acc


class ControllerStack:
    """Builds the members named in a ``StackConfig`` and turns actions into torques."""

    def __init__(self, cfg: StackConfig | Any, num_envs: int, dt: float, ablation: str = "none",
                 tau_limits: np.ndarray = robot.TORQUE_LIMITS):
        """tau_limits: (12,) [N·m] the actuator's effort limits; the stack's torque is clipped
        to them and the torque controller's action spans them."""
        reg = registered()
        members = dict(cfg.members or {})
        _check_choice("controller.mix", cfg.mix, MIXES)
        _check_choice("controller.granularity", cfg.granularity, tuple(GRANULARITY_SLOTS))
        _check_choice("ablation", ablation, tuple(ABLATIONS))
        if not (np.isfinite(cfg.pd.kp) and np.isfinite(cfg.pd.kd) and cfg.pd.kp >= 0 and cfg.pd.kd >= 0):
            raise ConfigError(f"controller.pd: gains must be finite and >= 0, got kp={cfg.pd.kp}, kd={cfg.pd.kd}")
        if not members:
            raise ConfigError("controller.members: list at least one controller; allowed: " + ", ".join(sorted(reg)))
        self.num_envs = num_envs
        self.kp, self.kd = float(cfg.pd.kp), float(cfg.pd.kd)
        self.members: dict[str, Controller] = {}
        for name, params in members.items():
            if name not in reg:
                raise ConfigError(f"controller.members.{name}: unknown controller; allowed: {', '.join(sorted(reg))}")
            cls = reg[name]
            self.members[name] = cls(num_envs, _make_params(cls, name, params), dt)
            self.members[name].tau_limits = np.asarray(tau_limits, dtype=float)
        for name, m in self.members.items():
            if m.kind != "torque" and m.kind not in CONVERTERS:
                raise ConfigError(
                    f"controller.members.{name}: kind {m.kind!r} has no converter to torque; "
                    f"allowed kinds: torque, {', '.join(CONVERTERS)}"
                )
        slots = GRANULARITY_SLOTS[cfg.granularity]
        pos = [n for n, m in self.members.items() if m.kind == "position"]
        tq = [n for n, m in self.members.items() if m.kind == "torque"]
        self.position = _Group(pos, num_envs, cfg.mix, slots) if pos else None
        self.torque_group = _Group(tq + (["pd"] if pos else []), num_envs, cfg.mix, slots)
        self.needs_base_state = any(m.needs_base_state for m in self.members.values())
        self.ablation = ablation
        for kind in ABLATIONS[ablation]:
            self._switch_off(kind)
        dims = [m.action_dim for m in self.members.values()]
        self._splits = np.cumsum(dims + [g.num_logits for g in self._groups()])[:-1]
        self.action_dim = int(sum(dims) + sum(g.num_logits for g in self._groups()))
        self.tau_limits = np.asarray(tau_limits, dtype=float)
        self.q_star = np.tile(robot.DEFAULT_JOINT_POS, (num_envs, 1))

    def _groups(self) -> list[_Group]:
        return [g for g in (self.position, self.torque_group) if g is not None]

    def _switch_off(self, kind: str) -> None:
        g = self.torque_group if kind == "torque" else self.position
        if g is None:
            return
        for i, name in enumerate(g.names):
            if name != "pd" and self.members[name].kind == kind:
                g.active[i] = 0.0

    def action_layout(self) -> dict[str, slice]:
        """Name -> slice of the action vector: each member, then each group's logits."""
        names = list(self.members) + [f"logits/{g.names[0]}" for g in self._groups()]
        bounds = [0, *self._splits.tolist(), self.action_dim]
        return {n: slice(a, b) for n, a, b in zip(names, bounds[:-1], bounds[1:]) if b > a}

    def reset(self, ids: np.ndarray, state: RobotState) -> None:
        for m in self.members.values():
            m.reset(ids, state)

    def process(self, action: np.ndarray, state: RobotState) -> None:
        """Once per policy step. action: (n, action_dim) raw policy output.

        Non-finite values become 0. Member slices are clipped to [-1, 1]; weight
        logits only to ±LOGIT_CLIP, so weights can approach 0 and 1.
        """
        action = np.nan_to_num(np.asarray(action, dtype=np.float64), nan=0.0, posinf=1e3, neginf=-1e3)
        parts = np.split(action, self._splits, axis=1)
        off = self._off_members()
        for (name, m), a in zip(self.members.items(), parts):
            a = np.clip(a, -1.0, 1.0)
            m.process(np.zeros_like(a) if name in off else a, state)
        for g, logits in zip(self._groups(), parts[len(self.members):]):
            g.set_weights(np.clip(logits, -LOGIT_CLIP, LOGIT_CLIP))

    def _off_members(self) -> set[str]:
        off = set()
        for g in self._groups():
            off.update(n for n, a in zip(g.names, g.active) if a == 0.0 and n != "pd")
        return off

    def torque(self, state: RobotState) -> np.ndarray:
        """Every substep: (n, 12) joint torques [N·m], clipped to the motor limits."""
        outs = [self.members[n].output(state) for n in self.torque_group.names if n != "pd"]
        if self.position is not None:
            self.q_star = self.position.blend([self.members[n].output(state) for n in self.position.names])
            outs.append(self.kp * (self.q_star - state.q) - self.kd * state.dq)
        tau = self.torque_group.blend(outs)
        return np.clip(tau, -self.tau_limits, self.tau_limits)

    def weights(self) -> dict[str, np.ndarray]:
        """Member name -> (n,) mean weight over joints (the figures' w_pos, w_tau), for
        groups whose weights are learned (mix: soft, two or more members)."""
        out = {}
        for g in self._groups():
            if g.k > 1 and g.mix == "soft":
                for i, name in enumerate(g.names):
                    out[name] = g.weights[:, i].mean(axis=1)
        return out

    def metrics(self) -> dict[str, float]:
        out: dict[str, float] = {}
        for m in self.members.values():
            out.update(m.metrics())
        return out


def _check_choice(key: str, value: str, allowed: tuple) -> None:
    if value not in allowed:
        raise ConfigError(f"{key}={value!r} is not allowed; allowed: {', '.join(allowed)}")


def _make_params(cls: type[Controller], name: str, params: Any):
    params = dict(params or {})
    known = {f.name for f in fields(cls.Params)}
    unknown = sorted(set(params) - known)
    if unknown:
        raise ConfigError(
            f"controller.members.{name}.{unknown[0]}: unknown parameter; allowed: {', '.join(sorted(known)) or '(none)'}"
        )
    return cls.Params(**params)
