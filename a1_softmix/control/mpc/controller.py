"""Convex-MPC baseline: trot gait, centroidal MPC for stance forces, Raibert swing legs.

The paper's MPC baseline (Google's motion_imitation mpc_controller, after Di Carlo et
al. 2018) as one torque controller. It reads the *true* base state from the simulator
(position, orientation, world-frame velocities: ``needs_base_state``), as the reference
does, and tracks ``state.command`` (body-frame vx, vy, wz). Besides the reference it
shortens the stance time with speed, feeds the velocity error back into the footholds,
places stance feet along the predicted COM path in the horizon, models the whole
robot's mass/COM/inertia from the URDF, and weights position height, roll/pitch and
their rates so the body holds its height and pitch at 1.6 m/s.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from a1_softmix import kinematics, robot
from a1_softmix.control.base import Controller, register
from a1_softmix.control.mpc import swing
from a1_softmix.control.mpc.gait import TrotGait
from a1_softmix.control.mpc.model import body_model
from a1_softmix.control.mpc.qp import QPConfig, SparseMPC, rot_z
from a1_softmix.sim.state import RobotState

# Neutral toe position under each hip in the trunk frame (the thigh sits l0 outward).
SOLVE_TIMES_LEN = 8192  # slots of the solve_times ring buffer

_NEUTRAL = robot.HIP_OFFSETS + np.outer(robot.LEG_SIDE, [0.0, robot.L0, 0.0])  # (4, 3)


def quat_to_matrix(quat: np.ndarray) -> np.ndarray:
    """(n, 4) quaternions (x, y, z, w) -> (n, 3, 3) rotation matrices (body -> world)."""
    x, y, z, w = np.moveaxis(quat, -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        -2,
    )


def matrix_to_rpy(R: np.ndarray) -> np.ndarray:
    """(n, 3, 3) -> (n, 3) roll, pitch, yaw [rad] (Z-Y-X convention)."""
    roll = np.arctan2(R[:, 2, 1], R[:, 2, 2])
    pitch = np.arcsin(np.clip(-R[:, 2, 0], -1.0, 1.0))
    yaw = np.arctan2(R[:, 1, 0], R[:, 0, 0])
    return np.stack([roll, pitch, yaw], -1)


@register("mpc")
class MPCController(Controller):
    """Convex MPC trot; consumes no policy action (``action_dim`` 0)."""

    kind = "torque"
    needs_base_state = True

    @dataclass
    class Params:
        # MPC
        horizon: int = 10  # steps
        mpc_dt: float = 0.025  # MPC step [s]
        solve_every: int = 2  # physics substeps per MPC solve (2 at 5 ms = 100 Hz)
        mass: float | None = None  # [kg]; None: sum of the URDF's link masses
        inertia: list | None = None  # (3, 3) [kg m²]; None: URDF composite, standing pose
        weights: list = field(
            # roll, pitch, yaw, x, y, z, ωx, ωy, ωz, vx, vy, vz
            default_factory=lambda: [20.0, 20.0, 5.0, 0.5, 0.5, 50.0, 0.5, 0.5, 1.0, 10.0, 10.0, 1.0]
        )
        force_weight: float = 1e-5  # [1/N²]
        friction: float = 0.6  # friction pyramid μ (the ground has 10; stay safe)
        fz_min: float = 1.0  # normal force of a stance foot [N]
        fz_max: float = 200.0  # [N]
        eps_abs: float = 1e-3
        eps_rel: float = 1e-3
        max_iter: int = 200
        osqp_rho: float = 0.1  # initial ADMM step
        osqp_scaling: int = 0  # Ruiz passes (0: the QP is pre-scaled)
        osqp_check_termination: int = 5  # convergence check interval [iterations]
        # Body
        body_height: float = 0.26  # trunk COM above the ground [m]
        # Gait (trot)
        swing_time: float = 0.16  # [s]
        stance_max: float = 0.30  # stance time at standstill [s]
        stance_min: float = 0.16  # shortest stance time [s]
        stance_slope: float = 0.09  # stance shortening [s per m/s of command]
        # Swing legs
        swing_height: float = 0.08  # apex clearance [m]
        raibert_gain: float = 0.1  # foothold velocity feedback [s]
        swing_kp: list = field(default_factory=lambda: [60.0, 60.0, 60.0])  # [N·m/rad]
        swing_kd: list = field(default_factory=lambda: [0.8, 0.8, 0.6])  # [N·m·s/rad]

    def __init__(self, num_envs: int, params: "MPCController.Params | dict | None", dt: float):
        if params is None:
            params = self.Params()
        elif isinstance(params, dict):
            params = self.Params(**params)
        super().__init__(num_envs, params, dt)
        p = params
        model = body_model()
        self.mass = float(p.mass) if p.mass is not None else model.mass
        inertia = np.array(p.inertia, dtype=np.float64) if p.inertia is not None else model.inertia
        self.com_offset = model.com  # (3,) whole COM from the trunk COM, trunk axes [m]
        self.trunk_com = model.trunk_com  # (3,) trunk COM in the trunk frame [m]
        self.qp_config = QPConfig(
            horizon=p.horizon, dt=p.mpc_dt, mass=self.mass, inertia=inertia.reshape(3, 3),
            weights=np.asarray(p.weights, dtype=np.float64), force_weight=p.force_weight,
            friction=p.friction, fz_min=p.fz_min, fz_max=p.fz_max,
            eps_abs=p.eps_abs, eps_rel=p.eps_rel, max_iter=p.max_iter, rho=p.osqp_rho,
            scaling=p.osqp_scaling, check_termination=p.osqp_check_termination,
        )
        self.qp = SparseMPC(num_envs, self.qp_config, robot.GRAVITY)
        self.gait = TrotGait(num_envs, p.swing_time, p.stance_max, p.stance_min, p.stance_slope)
        self.kp = np.tile(p.swing_kp, robot.NUM_LEGS)
        self.kd = np.tile(p.swing_kd, robot.NUM_LEGS)
        n = num_envs
        self.forces = np.zeros((n, 4, 3))  # current stance forces, world axes [N]
        self.has_solution = np.zeros(n, bool)
        self.liftoff = np.zeros((n, 4, 3))  # toe position at lift-off, world [m]
        self.foot_z = np.zeros((n, 4))  # last stance toe height per leg [m]
        self.prev_contact = np.ones((n, 4), bool)
        self.substep = 0
        self.fallbacks = 0
        # Ring buffer of recent MPC durations per robot solve (build share + OSQP) [s];
        # NaN until written. Robot solves of one MPC step fill consecutive slots.
        self.solve_times = np.full(SOLVE_TIMES_LEN, np.nan)
        self._solve_count = 0  # total solves written (slot = count mod length)

    @property
    def action_dim(self) -> int:
        return 0

    # -- protocol ---------------------------------------------------------------------

    def reset(self, ids: np.ndarray, state: RobotState) -> None:
        ids = np.asarray(ids)
        self.gait.reset(ids)
        kin = self._kinematics(state)
        self.liftoff[ids] = kin["feet"][ids]
        self.foot_z[ids] = kin["feet"][ids, :, 2]
        self.prev_contact[ids] = True
        self.forces[ids] = 0.0
        self.forces[ids, :, 2] = self.mass * robot.GRAVITY / 4
        self.has_solution[ids] = False

    def process(self, action: np.ndarray, state: RobotState) -> None:
        self.gait.set_speed(np.linalg.norm(state.command[:, :2], axis=-1))

    def output(self, state: RobotState) -> np.ndarray:
        kin = self._kinematics(state)
        contact = self.gait.contact()  # (n, 4)
        lifted = self.prev_contact & ~contact
        self.liftoff[lifted] = kin["feet"][lifted]
        self.foot_z = np.where(contact, kin["feet"][..., 2], self.foot_z)
        self.prev_contact = contact
        footholds = self._footholds(state, kin)
        if self.substep % self.params.solve_every == 0:
            self._solve(state, kin, footholds)
        tau = self._torques(state, kin, contact, footholds)
        self.gait.advance(self.dt)
        self.substep += 1
        return tau

    def solve_times_valid(self) -> np.ndarray:
        """(k,) the filled part of ``solve_times`` [s], in no particular order."""
        return self.solve_times[: min(self._solve_count, len(self.solve_times))]

    def metrics(self) -> dict[str, float]:
        return {"mpc_qp_fallbacks": float(self.fallbacks)}

    # -- pieces -----------------------------------------------------------------------

    def _kinematics(self, state: RobotState) -> dict[str, np.ndarray]:
        """Base frame, whole-robot COM state and toe positions, all world axes."""
        R = quat_to_matrix(state.base_quat)  # (n, 3, 3)
        com_arm = R @ self.com_offset  # (n, 3) trunk COM -> whole COM
        com = state.base_pos + com_arm
        com_vel = state.base_lin_vel + np.cross(state.base_ang_vel, com_arm)
        # Trunk origin: the base position is the trunk COM, not the trunk frame.
        origin = state.base_pos - R @ self.trunk_com
        feet_trunk = kinematics.leg_fk(state.q) + robot.HIP_OFFSETS  # (n, 4, 3)
        feet = origin[:, None] + np.einsum("nij,nlj->nli", R, feet_trunk)
        rpy = matrix_to_rpy(R)
        return {"R": R, "rpy": rpy, "com": com, "com_vel": com_vel, "origin": origin, "feet": feet}

    def _ground(self) -> np.ndarray:
        """(n,) ground height estimate [m]: mean of the toes' last stance heights."""
        return self.foot_z.mean(axis=1) - robot.TOE_RADIUS

    def _cmd_world(self, state: RobotState, yaw: np.ndarray) -> np.ndarray:
        """(n, 2) commanded planar velocity in world axes [m/s]."""
        return np.einsum("nij,nj->ni", rot_z(yaw)[:, :2, :2], state.command[:, :2])

    def _neutral_xy(self, yaw: np.ndarray) -> np.ndarray:
        """(n, 4, 2) neutral toe positions relative to the COM, world axes [m]."""
        rel = _NEUTRAL - self.com_offset - self.trunk_com  # trunk axes, from the whole COM
        return np.einsum("nij,lj->nli", rot_z(yaw)[:, :2, :2], rel[:, :2])

    def _footholds(self, state: RobotState, kin: dict) -> np.ndarray:
        """(n, 4, 3) touchdown points of the swing legs, world [m] (updated every step)."""
        p = self.params
        t_left = self.gait.swing_time_left()  # (n, 4)
        yaw = kin["rpy"][:, 2]
        wz = state.command[:, 2]
        # Hip position at touchdown: the body keeps its velocity and turns at wz.
        yaw_td = yaw[:, None] + wz[:, None] * t_left  # (n, 4)
        rel = (_NEUTRAL - self.com_offset - self.trunk_com)[:, :2]  # (4, 2)
        c, s = np.cos(yaw_td), np.sin(yaw_td)
        hip_xy = np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], -1)
        vel_xy = kin["com_vel"][:, :2]
        rel_td = swing.raibert_foothold(
            hip_xy, vel_xy, self._cmd_world(state, yaw), wz, self.gait.stance,
            p.raibert_gain, p.body_height,
        )
        xy = kin["com"][:, None, :2] + vel_xy[:, None] * t_left[..., None] + rel_td
        z = self._ground()[:, None] + robot.TOE_RADIUS
        return np.concatenate([xy, np.broadcast_to(z, xy.shape[:2])[..., None]], -1)

    def _solve(self, state: RobotState, kin: dict, footholds: np.ndarray) -> None:
        """Run the MPC for every robot and update ``self.forces``."""
        t0 = time.perf_counter()
        p, n, N = self.params, self.num_envs, self.params.horizon
        t = np.arange(N) * p.mpc_dt  # (N,) start of each step [s]
        rpy, yaw = kin["rpy"], kin["rpy"][:, 2]
        wz = state.command[:, 2]
        v_cmd = self._cmd_world(state, yaw)  # (n, 2)
        x0 = np.concatenate([rpy, kin["com"], state.base_ang_vel, kin["com_vel"]], -1)
        # Reference x_1..x_N: level body at the set height, moving at the command.
        z_ref = self._ground() + p.body_height + (kin["R"] @ self.com_offset)[:, 2]
        t1 = (t + p.mpc_dt)[None, :]  # (1, N)
        x_ref = np.zeros((n, N, 12))
        x_ref[:, :, 2] = yaw[:, None] + wz[:, None] * t1
        x_ref[:, :, 3:5] = kin["com"][:, None, :2] + v_cmd[:, None] * t1[..., None]
        x_ref[:, :, 5] = z_ref[:, None]
        x_ref[:, :, 8] = wz[:, None]
        x_ref[:, :, 9:11] = v_cmd[:, None]
        # Feet over the horizon: a foot standing since now stays put; any other stance
        # foot stands where its swing will put it (future touchdowns: neutral point).
        contact = self.gait.contact(t)  # (n, N, 4)
        still = np.cumprod(contact & contact[:, :1], axis=1).astype(bool)
        com_t = np.concatenate([x_ref[:, :, 3:5], np.repeat(z_ref[:, None], N, 1)[..., None]], -1)
        later = com_t[:, :, None, :2] + self._neutral_xy(yaw)[:, None] + (
            v_cmd * self.gait.stance[:, None] / 2
        )[:, None, None]
        planned = np.where(
            (~contact[:, :1])[..., None], footholds[:, None, :, :2], later
        )  # (n, N, 4, 2)
        feet = np.where(still[..., None], kin["feet"][:, None], np.concatenate(
            [planned, np.broadcast_to(footholds[:, None, :, 2:], planned.shape[:-1] + (1,))], -1
        ))
        r = feet - com_t[:, :, None, :]  # (n, N, 4, 3)
        r[..., 2] -= robot.TOE_RADIUS  # forces act at the contact point, below the toe centre
        data = self.qp.build(x0, x_ref, r, contact)
        t_build = (time.perf_counter() - t0) / n
        for i in range(n):
            t_i = time.perf_counter()
            plan, _status = self.qp.solve_one(i, data)
            if plan is None:
                self._fallback(i, contact[i, 0])
            else:
                self.forces[i] = plan[0]
                self.has_solution[i] = True
            self.solve_times[self._solve_count % SOLVE_TIMES_LEN] = t_build + time.perf_counter() - t_i
            self._solve_count += 1

    def _fallback(self, i: int, contact: np.ndarray) -> None:
        """No QP solution: keep the previous forces on the feet still standing, or, with
        none, share the weight equally among the stance feet."""
        self.fallbacks += 1
        if self.has_solution[i]:
            self.forces[i] *= contact[:, None]
            if self.forces[i, :, 2].sum() > 0.5 * self.mass * robot.GRAVITY:
                return
        self.forces[i] = 0.0
        self.forces[i, :, 2] = self.mass * robot.GRAVITY * contact / max(contact.sum(), 1)

    def _torques(
        self, state: RobotState, kin: dict, contact: np.ndarray, footholds: np.ndarray
    ) -> np.ndarray:
        """(n, 12) joint torques: τ = -Jᵀ f for stance legs, joint PD on swing legs."""
        p = self.params
        R = kin["R"]
        f_trunk = np.einsum("nji,nlj->nli", R, self.forces * contact[..., None])
        tau_stance = swing.stance_torques(state.q, f_trunk)
        prog = self.gait.swing_progress()
        pos, dpos = swing.swing_curve(self.liftoff, footholds, prog, p.swing_height)
        vel = dpos / p.swing_time  # world [m/s]
        origin = kin["origin"]
        target_hip = np.einsum("nji,nlj->nli", R, pos - origin[:, None]) - robot.HIP_OFFSETS
        # Toe velocity relative to the translating trunk, trunk axes. The body's angular
        # velocity is left out on purpose: feeding it back makes the heavy swing legs
        # counter-rotate against the light trunk, which excites roll.
        vel_trunk = np.einsum("nji,nlj->nli", R, vel - state.base_lin_vel[:, None])
        tau_swing = swing.joint_pd(state.q, state.dq, target_hip, vel_trunk, self.kp, self.kd)
        stance = np.repeat(contact, 3, axis=1)  # (n, 12)
        return np.where(stance, tau_stance, tau_swing)
