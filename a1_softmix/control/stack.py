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


@dataclass(frozen=True)
class StackLayout:
    """What a stack's config fixes, read from the controller classes without building any.

    parts: (name, width) of each piece of the action vector in order: each member's
        actions, then each group's weight logits (``logits/<first member>``), widths may be 0.
    weight_names: the keys of ``ControllerStack.weights()`` (learned weights only).
    metric_names: the keys of ``ControllerStack.metrics()``.
    """

    parts: tuple[tuple[str, int], ...]
    weight_names: tuple[str, ...]
    metric_names: tuple[str, ...]
    needs_base_state: bool

    @property
    def action_dim(self) -> int:
        """Length of the policy's action vector."""
        return sum(w for _, w in self.parts)

    def action_slices(self) -> dict[str, slice]:
        """Name -> slice of the action vector, for the parts with a width."""
        out, start = {}, 0
        for name, width in self.parts:
            if width:
                out[name] = slice(start, start + width)
            start += width
        return out


def stack_layout(cfg: StackConfig | Any) -> StackLayout:
    """The layout of the stack ``cfg`` describes (action size and slices, weight and metric
    names); ConfigError naming the key for an unknown mix, granularity, member or kind."""
    reg = registered()
    members = list(cfg.members or {})
    _check_choice("controller.mix", cfg.mix, MIXES)
    _check_choice("controller.granularity", cfg.granularity, tuple(GRANULARITY_SLOTS))
    if not members:
        raise ConfigError("controller.members: list at least one controller; allowed: " + ", ".join(sorted(reg)))
    for name in members:
        if name not in reg:
            raise ConfigError(f"controller.members.{name}: unknown controller; allowed: {', '.join(sorted(reg))}")
        if reg[name].kind != "torque" and reg[name].kind not in CONVERTERS:
            raise ConfigError(
                f"controller.members.{name}: kind {reg[name].kind!r} has no converter to torque; "
                f"allowed kinds: torque, {', '.join(CONVERTERS)}"
            )
    classes = {name: reg[name] for name in members}
    pos = [n for n, c in classes.items() if c.kind == "position"]
    groups = ([pos] if pos else []) + [[n for n, c in classes.items() if c.kind == "torque"] + (["pd"] if pos else [])]
    slots = GRANULARITY_SLOTS[cfg.granularity]
    soft = cfg.mix == "soft"
    parts = [(n, int(c.action_dim)) for n, c in classes.items()]
    parts += [(f"logits/{g[0]}", (len(g) - 1) * slots if soft else 0) for g in groups]
    weight_names = [n for g in groups if soft and len(g) > 1 for n in g]
    if slots > 1:  # weights per leg (or joint): each member's mean over each leg's joints too
        weight_names += [f"{n}@{leg}" for g in groups if soft and len(g) > 1 for n in g for leg in robot.LEGS]
    metric_names = list(dict.fromkeys(m for c in classes.values() for m in c.metric_names))
    return StackLayout(tuple(parts), tuple(weight_names), tuple(metric_names),
                       any(c.needs_base_state for c in classes.values()))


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
        _check_choice("ablation", ablation, tuple(ABLATIONS))
        if not (np.isfinite(cfg.pd.kp) and np.isfinite(cfg.pd.kd) and cfg.pd.kp >= 0 and cfg.pd.kd >= 0):
            raise ConfigError(f"controller.pd: gains must be finite and >= 0, got kp={cfg.pd.kp}, kd={cfg.pd.kd}")
        self.layout = stack_layout(cfg)  # checks the mix, granularity, member names and kinds
        self.num_envs = num_envs
        self.kp, self.kd = float(cfg.pd.kp), float(cfg.pd.kd)
        self.members: dict[str, Controller] = {}
        for name, params in members.items():
            cls = reg[name]
            self.members[name] = cls(num_envs, _make_params(cls, name, params), dt)
            self.members[name].tau_limits = np.asarray(tau_limits, dtype=float)
        slots = GRANULARITY_SLOTS[cfg.granularity]
        self.layout_slots = slots
        pos = [n for n, m in self.members.items() if m.kind == "position"]
        tq = [n for n, m in self.members.items() if m.kind == "torque"]
        self.position = _Group(pos, num_envs, cfg.mix, slots) if pos else None
        self.torque_group = _Group(tq + (["pd"] if pos else []), num_envs, cfg.mix, slots)
        self.needs_base_state = any(m.needs_base_state for m in self.members.values())
        self.ablation = ablation
        for kind in ABLATIONS[ablation]:
            self._switch_off(kind)
        self._splits = np.cumsum([w for _, w in self.layout.parts])[:-1]
        self.action_dim = self.layout.action_dim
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
        return self.layout.action_slices()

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
        groups whose weights are learned (mix: soft, two or more members); with weights per leg
        or joint, also '<member>@<leg>' -> (n,) its mean over that leg's joints (StackLayout)."""
        out, legs = {}, {}
        for g in self._groups():
            if g.k > 1 and g.mix == "soft":
                for i, name in enumerate(g.names):
                    out[name] = g.weights[:, i].mean(axis=1)
                    if self.layout_slots > 1:  # (n, 12) -> per leg, as StackLayout.weight_names
                        per_leg = g.weights[:, i].reshape(-1, robot.NUM_LEGS, robot.JOINTS_PER_LEG).mean(axis=2)
                        legs.update({f"{name}@{leg}": per_leg[:, j] for j, leg in enumerate(robot.LEGS)})
        return {**out, **legs}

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
