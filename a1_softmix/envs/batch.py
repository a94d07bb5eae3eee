"""One batch of robots stepped in lock-step: controller stack, physics, task, observation.

A batch reads its action from and writes its results to named numpy arrays (``buffers``)
whose layout ``buffer_spec`` derives from the config. In-process they are plain arrays;
in the pool they are views of one shared-memory block, each worker owning a row range.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from a1_softmix import observations, robot, sanity
from a1_softmix.control.stack import ControllerStack, stack_layout
from a1_softmix.rotations import rotate_inverse, yaw_quat
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.state import RobotState
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import SimConfig, World, make_world, robots_per_world
from a1_softmix.tasks.rewards import RewardInputs
from a1_softmix.tasks.task import Task, TaskConfig


@dataclass
class ResetNoise:
    joint_pos: float = 0.05  # joint angles ~ default + U(-a, a) [rad]
    yaw: float = 0.2  # heading ~ U(-a, a) [rad]
    height: float = 0.02  # extra drop height ~ U(0, a) [m]


@dataclass
class BatchSpec:
    """Everything a worker needs to build its batch (picklable)."""

    num_total: int
    seed: int
    sim: SimConfig
    terrain: TerrainConfig
    task: TaskConfig
    controller: object  # StackConfig or a DictConfig of the same shape
    reset_noise: ResetNoise
    ablation: str = "none"
    actuator: ActuatorConfig = field(default_factory=ActuatorConfig)
    sanity: bool = False  # record the physics sanity columns (evaluation; costs link reads)


def buffer_spec(spec: BatchSpec) -> dict[str, tuple[tuple, np.dtype]]:
    """Name -> (shape, dtype) of each shared array, for all ``num_total`` robots."""
    n = spec.num_total
    layout = stack_layout(spec.controller)
    task = Task(spec.task)
    n_w = len(layout.weight_names)
    n_m = max(1, len(layout.metric_names))
    return {
        "action": ((n, layout.action_dim), np.float32),  # in: raw policy output
        "ep_len": ((n,), np.int32),  # in/out: policy steps since the episode started
        "obs": ((n, observations.OBS_DIM), np.float32),
        "reward": ((n,), np.float32),  # per-step reward × policy dt
        "terminated": ((n,), np.bool_),
        "timed_out": ((n,), np.bool_),
        "ep_terms": ((n, len(task.terms)), np.float32),  # finished episodes' term sums (× dt)
        "lin_vel_b": ((n, 3), np.float32),  # this step's motion, before any reset
        "ang_vel_b": ((n, 3), np.float32),
        "contact": ((n, 4), np.bool_),
        "weights": ((n, max(n_w, 1)), np.float32),
        "command": ((n, 3), np.float32),  # the command of the (possibly new) episode
        "nonfinite": ((n,), np.int32),  # resets forced by a non-finite state (cumulative)
        "ctrl_metrics": ((n, n_m), np.float64),  # controller counters; sum the rows
        "sanity": ((n, len(sanity.FIELDS)), np.float64),  # this step's sanity.FIELDS, before any reset
    }


def make_worlds(spec: BatchSpec, lo: int, hi: int, actuator: Actuator) -> list[tuple[World, slice]]:
    """Robots lo:hi in worlds of ``robots_per_world`` (sim/world.py), each with its slice of
    lo:hi, on the engine ``sim.engine``; the actuator gives each engine its joint speed clamp
    and rotor inertia."""
    ids, per = np.arange(lo, hi), robots_per_world(spec.sim, hi - lo)
    return [(make_world(ids[a : a + per], spec.num_total, spec.sim, spec.terrain, actuator),
             slice(a, min(a + per, hi - lo)))
            for a in range(0, hi - lo, per)]


def allocate(spec: BatchSpec) -> dict[str, np.ndarray]:
    return {k: np.zeros(shape, dtype) for k, (shape, dtype) in buffer_spec(spec).items()}


_F32_MAX = float(np.finfo(np.float32).max)


def _f32_finite(x: np.ndarray) -> np.ndarray:
    """Finite once cast to float32, the learner's dtype: a finite 1e39 becomes inf there."""
    return np.abs(x) < _F32_MAX  # False for inf and NaN too

class RobotBatch:
    """Robots ``lo:hi`` of the population, in worlds (make_worlds)."""

    def __init__(self, spec: BatchSpec, lo: int, hi: int, buffers: dict[str, np.ndarray]):
        self.spec = spec
        self.lo, self.hi, self.n = lo, hi, hi - lo
        self.buf = {k: v[lo:hi] for k, v in buffers.items()}
        sim = spec.sim
        self.policy_dt = sim.dt * sim.decimation
        self.max_len = int(round(spec.task.episode_s / self.policy_dt))
        ids = np.arange(lo, hi)
        self.actuator = Actuator(spec.actuator)
        self.worlds = make_worlds(spec, lo, hi, self.actuator)
        self.spawn = np.concatenate([w.spawn for w, _ in self.worlds])
        self.stack = ControllerStack(spec.controller, self.n, sim.dt, spec.ablation, self.actuator.effort_limit)
        self.task = Task(spec.task)
        self.rngs = [np.random.default_rng([spec.seed, int(i)]) for i in ids]
        self.state = RobotState.zeros(self.n)
        self.trunk_contact = np.zeros(self.n, dtype=bool)
        self.q_hist = np.zeros((self.n, observations.HISTORY, robot.NUM_JOINTS))
        self.ep_sums = np.zeros((self.n, len(self.task.terms)))
        self.tau_sq = np.zeros(self.n)
        self.sanity = sanity.Recorder(self.n, self.actuator, sim.dt) if spec.sanity else None
        self._unclamped = np.zeros(self.n)  # fastest joint before the engine's clamp, per substep
        self._damped_at = np.zeros((self.n, 12))  # the speeds each engine took the damping at
        # On uneven ground start above the highest bump (+2 cm for the joint noise).
        self.spawn_z = robot.STANDING_HEIGHT + (spec.terrain.height_range + 0.02 if spec.terrain.uneven else 0.0)

    # --- episode bookkeeping --------------------------------------------------------
    def reset_all(self) -> None:
        self._reset(np.arange(self.n))
        self._write_obs()

    def _reset(self, idx: np.ndarray) -> None:
        if len(idx) == 0:
            return
        noise = self.spec.reset_noise
        k = len(idx)
        q = np.empty((k, 12))
        pos = np.empty((k, 3))
        yaw = np.empty(k)
        cmd = np.empty((k, 3))
        for j, i in enumerate(idx):  # each robot draws from its own stream
            rng = self.rngs[i]
            cmd[j] = self.task.sample_command(rng)
            q[j] = robot.DEFAULT_JOINT_POS + rng.uniform(-noise.joint_pos, noise.joint_pos, 12)
            yaw[j] = rng.uniform(-noise.yaw, noise.yaw)
            pos[j] = [*self.spawn[i], self.spawn_z + rng.uniform(0.0, noise.height)]
        q = np.clip(q, robot.JOINT_LOWER, robot.JOINT_UPPER)
        quat = yaw_quat(yaw)
        for w, sl in self.worlds:
            m = (idx >= sl.start) & (idx < sl.stop)
            if m.any():
                w.reset_robots(idx[m] - sl.start, pos[m], quat[m], q[m])
        st = self.state
        st.q[idx], st.dq[idx] = q, 0.0
        st.base_pos[idx], st.base_quat[idx] = pos, quat
        st.base_lin_vel[idx] = st.base_ang_vel[idx] = 0.0
        st.foot_force[idx] = 0.0
        st.command[idx] = cmd
        st.time[idx] = 0.0
        self.q_hist[idx] = q[:, None, :]
        self.ep_sums[idx] = 0.0
        self.buf["ep_len"][idx] = 0
        self.buf["command"][idx] = cmd
        self.stack.reset(idx, st)

    # --- one policy step ---------------------------------------------------------------
    def _read_base(self) -> None:
        for w, sl in self.worlds:
            w.read_base(self.state, sl)
            w.read_contacts(self.state.foot_force[sl], self.trunk_contact[sl])

    def step(self) -> None:
        st, buf = self.state, self.buf
        self.stack.process(buf["action"], st)
        self.tau_sq[:] = 0.0
        rec = self.sanity
        if rec is not None:
            rec.start()
        for _ in range(self.spec.sim.decimation):
            if self.stack.needs_base_state:
                self._read_base()
            torque, damping = self.actuator.drive(self.stack.torque(st), st.dq)
            for w, sl in self.worlds:
                w.apply_torques(torque[sl], None if damping is None else damping[sl])
                w.step()
                w.read_joints(st.q[sl], st.dq[sl])
                if damping is not None:
                    self._damped_at[sl] = w.damping_speeds(st.dq[sl])
                if rec is not None:
                    w.read_unclamped_speed(self._unclamped[sl])
            tau = self.actuator.applied(torque, damping, self._damped_at)
            self.tau_sq += np.einsum("ij,ij->i", tau, tau)
            if rec is not None:
                rec.substep(tau, st.dq, self._unclamped)
        st.tau = tau
        if rec is not None:
            rec.finish(self.worlds, buf["sanity"])
        self.tau_sq /= self.spec.sim.decimation
        self._read_base()

        lin_b = rotate_inverse(st.base_quat, st.base_lin_vel)
        ang_b = rotate_inverse(st.base_quat, st.base_ang_vel)
        r, parts = self.task.reward(RewardInputs(lin_b, ang_b, st.command, self.tau_sq))
        finite = (
            _f32_finite(st.q).all(1) & _f32_finite(st.dq).all(1) & _f32_finite(st.base_pos).all(1)
            & _f32_finite(st.base_quat).all(1) & _f32_finite(st.base_lin_vel).all(1)
            & _f32_finite(st.base_ang_vel).all(1) & _f32_finite(r)
        )
        r = np.where(finite, r, 0.0)
        parts = np.where(finite[:, None], parts, 0.0)
        buf["nonfinite"] += ~finite

        up_z = rotate_inverse(st.base_quat, np.broadcast_to([0.0, 0.0, 1.0], (self.n, 3)))[:, 2]
        up_z = np.where(finite, up_z, 1.0)
        terminated = self.task.terminated(self.trunk_contact, up_z) | ~finite
        buf["ep_len"] += 1
        timed_out = (buf["ep_len"] >= self.max_len) & ~terminated
        self.ep_sums += parts * self.policy_dt
        st.time[:] = buf["ep_len"] * self.policy_dt

        buf["reward"][:] = r * self.policy_dt
        buf["terminated"][:] = terminated
        buf["timed_out"][:] = timed_out
        buf["lin_vel_b"][:] = np.where(finite[:, None], lin_b, 0.0)
        buf["ang_vel_b"][:] = np.where(finite[:, None], ang_b, 0.0)
        buf["contact"][:] = st.foot_contact
        w = self.stack.weights()
        if w:
            buf["weights"][:] = np.stack(list(w.values()), axis=1)
        for j, v in enumerate(self.stack.metrics().values()):
            buf["ctrl_metrics"][0, j] = v

        self.q_hist[:, 1:] = self.q_hist[:, :-1]
        self.q_hist[:, 0] = st.q
        done = np.flatnonzero(terminated | timed_out)
        buf["ep_terms"][done] = self.ep_sums[done]
        self._reset(done)
        self._write_obs()

    def _write_obs(self) -> None:
        st = self.state
        x = observations.ObsInputs(
            st.base_quat, st.base_lin_vel, st.base_ang_vel, st.command, self.q_hist, st.dq, st.foot_force
        )
        self.buf["obs"][:] = observations.compute(x)

    def close(self) -> None:
        for w, _ in self.worlds:
            w.close()
