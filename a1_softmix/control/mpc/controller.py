"""Convex-MPC baseline: trot gait, centroidal MPC for stance forces, Raibert swing legs.

The paper's MPC baseline (Google's motion_imitation mpc_controller, after Di Carlo et
al. 2018) as one torque controller. It reads the *true* base state from the simulator
(position, orientation, world-frame velocities: ``needs_base_state``), as the reference
does, and tracks ``state.command`` (body-frame vx, vy, wz). Besides the reference it
shortens the stance time with speed, feeds the velocity error back into the footholds,
places stance feet along the predicted COM path in the horizon, models the whole
robot's mass/COM/inertia from the URDF, and weights position height, roll/pitch and
their rates so the body holds its height and pitch at 1.6 m/s.

For uneven ground (see ``ground``): a foot carries load only once it has touched down
(measured contact; early touchdown ends a swing, a late one keeps reaching down), so a
robot dropped from the air does not launch itself; the ground is a plane fitted through
the feet's last contact points, which sets the footholds' heights, the body height and
the roll/pitch reference; swing apexes clear the higher end of each step. A robot
spawned above the ground lands on all four feet, standing, before it starts to trot. A
toe that sinks through the heightfield's sheet is pulled down by it (PyBullet flips the
contact normal once the toe centre is under a face); the robot then stands on its other
feet and pulls that leg up until it comes free, then lands again and trots on.

Timing: ``solve_times`` is a ring buffer (``SOLVE_TIMES_LEN`` float64 slots, NaN until
written) of the recent per-robot MPC durations [s] (that robot's share of the batched
QP build plus its OSQP solve); ``solve_times_valid()`` returns the written slots, e.g.
``np.median(ctrl.solve_times_valid())``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from a1_softmix import kinematics, robot
from a1_softmix.control.base import Controller, config_vector, register
from a1_softmix.control.mpc import ground, swing
from a1_softmix.control.mpc.gait import TrotGait
from a1_softmix.control.mpc.model import body_model
from a1_softmix.control.mpc.qp import QPConfig, SparseMPC
from a1_softmix.errors import ConfigError
from a1_softmix.rotations import cross, matrix_to_rpy, quat_to_matrix
from a1_softmix.sim.state import RobotState

# Neutral toe position under each hip in the trunk frame (the thigh sits l0 outward).
SOLVE_TIMES_LEN = 8192  # slots of the solve_times ring buffer

_Z = np.array([0.0, 0.0, 1.0])
_NEUTRAL = robot.HIP_OFFSETS + np.outer(robot.LEG_SIDE, [0.0, robot.L0, 0.0])  # (4, 3)


def _check(p) -> None:
    """ConfigError naming the first bad value of MPCController.Params (before any solve)."""
    key = "controller.members.mpc."
    for name in ("horizon", "max_iter", "osqp_check_termination"):
        if int(getattr(p, name)) != getattr(p, name) or getattr(p, name) < 1:
            raise ConfigError(f"{key}{name}={getattr(p, name)}: must be an integer >= 1")
    for name in ("mpc_dt", "solve_period", "friction", "fz_max", "eps_abs", "eps_rel", "osqp_rho",
                 "body_height", "swing_time", "stance_min", "stance_max"):
        if not getattr(p, name) > 0:
            raise ConfigError(f"{key}{name}={getattr(p, name)}: must be > 0")
    if not 0 <= p.fz_min < p.fz_max:
        raise ConfigError(f"{key}fz_min={p.fz_min}: must be in [0, fz_max={p.fz_max}) [N]")
    if p.stance_max < p.stance_min:
        raise ConfigError(f"{key}stance_max={p.stance_max}: must be >= stance_min={p.stance_min} [s]")
    if p.mass is not None and not p.mass > 0:
        raise ConfigError(f"{key}mass={p.mass}: must be > 0 [kg], or null for the URDF's")
    if p.inertia is not None:
        config_vector(key + "inertia", p.inertia, 9)
    if np.any(config_vector(key + "weights", p.weights, 12) < 0) or p.force_weight < 0:
        raise ConfigError(f"{key}weights, force_weight: must be >= 0")
    config_vector(key + "swing_kp", p.swing_kp, 3)
    config_vector(key + "swing_kd", p.swing_kd, 3)


@register("mpc")
class MPCController(Controller):
    """Convex MPC trot; consumes no policy action (``action_dim`` 0)."""

    kind = "torque"
    needs_base_state = True
    action_dim = 0
    metric_names = ("mpc_qp_fallbacks",)

    @dataclass
    class Params:
        """The MPC's parameters and their defaults (the one place they are written).

        conf/controller/mpc.yaml takes them from here as its Hydra schema, so a run's
        config records every value and ``controller.members.mpc.<name>=<value>`` sets one.
        """

        # MPC
        horizon: int = 10  # steps
        mpc_dt: float = 0.025  # MPC step [s]
        solve_period: float = 0.01  # one MPC solve every 10 ms (100 Hz), whatever the physics step [s]
        mass: float | None = None  # [kg]; None: sum of the URDF's link masses
        inertia: list | None = None  # (3, 3) [kg m²]; None: URDF composite, standing pose
        weights: list = field(
            # roll, pitch, yaw, x, y, z, ωx, ωy, ωz, vx, vy, vz
            default_factory=lambda: [20.0, 20.0, 5.0, 0.5, 0.5, 50.0, 0.5, 0.5, 1.0, 10.0, 10.0, 1.0]
        )
        force_weight: float = 1e-5  # [1/N²]
        friction: float = 0.6  # friction pyramid μ (the ground has 10; stay safe)
        fz_min: float = 1.0  # normal force bounds of a stance foot [N]
        fz_max: float = 200.0  # [N]
        # OSQP
        eps_abs: float = 1e-3
        eps_rel: float = 1e-3
        max_iter: int = 200
        osqp_rho: float = 0.1  # initial ADMM step
        osqp_scaling: int = 0  # Ruiz passes (0: the QP is pre-scaled)
        osqp_check_termination: int = 5  # convergence check interval [iterations]
        # Body
        body_height: float = 0.26  # trunk COM above the ground [m]
        slope_follow: float = 1.0  # share of the foot-estimated ground slope the body follows
        max_slope: float = 0.25  # clip of the roll/pitch reference from the slope [rad]
        # Gait (trot)
        swing_time: float = 0.16  # [s]
        stance_max: float = 0.30  # stance time at standstill [s]
        stance_min: float = 0.16  # shortest stance time [s]
        stance_slope: float = 0.09  # stance shortening [s per m/s of command]
        # Swing legs
        swing_height: float = 0.08  # apex clearance over the higher swing end [m]
        early_touchdown: float = 0.5  # swing progress after which foot contact ends the swing
        reach_speed: float = 0.5  # late touchdown: the toe target sinks this fast [m/s]
        reach_depth: float = 0.08  # ... down to this far below the foothold [m]
        land_settle: float = 0.1  # after a reset: stand this long on all four feet [s]
        caught_force: float = 10.0  # downward ground force that marks a toe caught under the terrain [N]
        caught_lift: float = 0.06  # a caught toe's target: this far above it [m]
        raibert_gain: float = 0.1  # foothold velocity feedback [s]
        max_drop: float = 0.03  # a swing toe's target: at most this far below the toe [m]
        swing_kp: list = field(default_factory=lambda: [60.0, 60.0, 60.0])  # [N·m/rad]
        swing_kd: list = field(default_factory=lambda: [0.8, 0.8, 0.6])  # [N·m·s/rad]

    def __init__(self, num_envs: int, params: "MPCController.Params | dict | None", dt: float):
        if params is None:
            params = self.Params()
        elif isinstance(params, dict):
            params = self.Params(**params)
        super().__init__(num_envs, params, dt)
        p = params
        _check(p)
        self.solve_every = max(1, int(round(p.solve_period / dt)))  # physics substeps per solve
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
        # Constant pieces of every solve, computed once.
        self._t = np.arange(p.horizon) * p.mpc_dt  # (N,) start of each MPC step [s]
        self._t1 = self._t + p.mpc_dt  # (N,) end of each step: times of x_1..x_N [s]
        self._rel = (_NEUTRAL - self.com_offset - self.trunk_com)[:, :2]  # (4, 2) trunk axes
        n = num_envs
        self.forces = np.zeros((n, 4, 3))  # current stance forces, world axes [N]
        self.has_solution = np.zeros(n, bool)
        self.liftoff = np.zeros((n, 4, 3))  # toe position at lift-off, world [m]
        self.ground_pts = np.zeros((n, 4, 3))  # each foot's last contact point, world [m]
        self.loaded = np.zeros((n, 4), bool)  # feet carrying load (see ground.stance_state)
        self.landing = np.ones(n, bool)  # standing on all feet after a reset, not trotting
        self.land_time = np.zeros(n)  # time spent with all four feet loaded [s]
        self.stand_clock = np.zeros(n)  # time since landing began (or a toe came free) [s]
        self.caught = np.zeros((n, 4), bool)  # toes the ground pulls down
        self.prev_sched = np.ones((n, 4), bool)  # scheduled stance at the previous substep
        self.substep = 0
        self.fallbacks = 0
        # Ring buffer of recent MPC durations per robot solve (its share of the batched
        # build + its OSQP solve) [s], for benchmarks (median, p99); NaN until written.
        # The robots of one MPC step fill consecutive slots; ``solve_times_valid``
        # returns the written part.
        self.solve_times = np.full(SOLVE_TIMES_LEN, np.nan)
        self._solve_count = 0  # solves written so far (next slot: count mod length)

    # -- protocol ---------------------------------------------------------------------

    def reset(self, ids: np.ndarray, state: RobotState) -> None:
        ids = np.asarray(ids)
        self.gait.reset(ids)
        kin = self._kinematics(state)
        self.liftoff[ids] = kin["feet"][ids]
        # Until a foot touches, assume the ground just under the lowest toe.
        self.ground_pts[ids] = kin["feet"][ids]
        self.ground_pts[ids, :, 2] = kin["feet"][ids, :, 2].min(-1, keepdims=True) - robot.TOE_RADIUS
        self.loaded[ids] = False
        self.landing[ids] = True
        self.land_time[ids] = 0.0
        self.stand_clock[ids] = 0.0
        self.caught[ids] = False
        self.prev_sched[ids] = True
        self.forces[ids] = 0.0
        self.forces[ids, :, 2] = self.mass * robot.GRAVITY / 4
        self.has_solution[ids] = False

    def process(self, action: np.ndarray, state: RobotState) -> None:
        self.gait.set_speed(np.linalg.norm(state.command[:, :2], axis=-1))

    def output(self, state: RobotState) -> np.ndarray:
        p = self.params
        kin = self._kinematics(state)
        feet = kin["feet"]
        measured = state.foot_contact
        # Landing after a reset (spawned up to 9 cm above the bumps): all four feet are
        # stance feet and the command is zero until they have all carried load for
        # land_settle; trotting straight away landed some robots on two feet and fell.
        # A caught toe restarts the landing with that leg lifting instead (trotting on
        # with it dragged robots over; standing on it never freed it).
        self.caught = state.foot_force[..., 2] < -p.caught_force
        stuck = self.caught.any(axis=1)
        self.landing |= stuck
        self.stand_clock = np.where(stuck, 0.0, self.stand_clock)
        sched = (self.gait.contact() | self.landing[:, None]) & ~self.caught  # (n, 4)
        prog = self.gait.swing_progress()
        loaded = ground.stance_state(sched, self.loaded, measured, prog, p.early_touchdown)
        loaded &= ~self.caught
        self.land_time = np.where(loaded.all(axis=1), self.land_time + self.dt, 0.0)
        self.landing &= self.land_time < p.land_settle
        cmd = np.where(self.landing[:, None], 0.0, state.command)  # (n, 3) tracked command
        # Lift-off: a foot stops carrying load, or its swing starts without it ever loading.
        lifted = ~loaded & (self.loaded | (self.prev_sched & ~sched))
        self.liftoff[lifted] = feet[lifted]
        self.loaded, self.prev_sched = loaded, sched
        contact_pt = feet - [0.0, 0.0, robot.TOE_RADIUS]
        # A caught toe sits below the surface: leave it out of the ground estimate.
        on_ground = (measured & ~self.caught)[..., None]
        self.ground_pts = np.where(on_ground, contact_pt, self.ground_pts)
        plane = ground.fit_plane(self.ground_pts)
        footholds = self._footholds(cmd, kin, plane)
        if self.substep % self.solve_every == 0:
            self._solve(state, cmd, kin, footholds, plane, loaded)
        tau = self._torques(state, kin, loaded, sched, footholds)
        self.gait.advance(self.dt, ~self.landing)
        self.stand_clock += self.dt
        self.substep += 1
        return tau

    def solve_times_valid(self) -> np.ndarray:
        """(k,) the written part of the ``solve_times`` ring buffer [s], unordered."""
        return self.solve_times[: min(self._solve_count, len(self.solve_times))]

    def metrics(self) -> dict[str, float]:
        return {"mpc_qp_fallbacks": float(self.fallbacks)}

    # -- pieces -----------------------------------------------------------------------

    def _kinematics(self, state: RobotState) -> dict[str, np.ndarray]:
        """Base frame, whole-robot COM state and toe positions, all world axes."""
        R = quat_to_matrix(state.base_quat)  # (n, 3, 3)
        com_arm = R @ self.com_offset  # (n, 3) trunk COM -> whole COM
        com = state.base_pos + com_arm
        com_vel = state.base_lin_vel + cross(state.base_ang_vel, com_arm)
        # Trunk origin: the base position is the trunk COM, not the trunk frame.
        origin = state.base_pos - R @ self.trunk_com
        feet_trunk = kinematics.leg_fk(state.q) + robot.HIP_OFFSETS  # (n, 4, 3)
        feet = origin[:, None] + np.einsum("nij,nlj->nli", R, feet_trunk)
        rpy = matrix_to_rpy(R)
        return {
            "R": R, "rpy": rpy, "com": com, "com_vel": com_vel, "com_arm": com_arm,
            "origin": origin, "feet": feet,
        }

    @staticmethod
    def _cmd_world(cmd: np.ndarray, yaw: np.ndarray) -> np.ndarray:
        """(n, 2) planar velocity of the body-frame command (n, 3) in world axes [m/s]."""
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy = cmd[:, 0], cmd[:, 1]
        return np.stack([c * vx - s * vy, s * vx + c * vy], -1)

    def _rotate_rel(self, yaw: np.ndarray) -> np.ndarray:
        """(n, k, 4, 2) neutral toe offsets from the COM for yaw (n, k) [rad], world axes."""
        c, s = np.cos(yaw)[..., None], np.sin(yaw)[..., None]
        x, y = self._rel[:, 0], self._rel[:, 1]
        return np.stack([c * x - s * y, s * x + c * y], -1)

    def _footholds(self, cmd: np.ndarray, kin: dict, plane: np.ndarray) -> np.ndarray:
        """(n, 4, 3) touchdown points of the swing legs (toe centres), world [m]; z on
        the ground plane estimated from the stance feet (updated every substep)."""
        p = self.params
        t_left = self.gait.swing_time_left()  # (n, 4)
        yaw = kin["rpy"][:, 2]
        wz = cmd[:, 2]
        # Hip position at touchdown: the body keeps its velocity and turns at wz.
        yaw_td = yaw[:, None] + wz[:, None] * t_left  # (n, 4)
        c, s = np.cos(yaw_td), np.sin(yaw_td)
        rel = self._rel
        hip_xy = np.stack([c * rel[:, 0] - s * rel[:, 1], s * rel[:, 0] + c * rel[:, 1]], -1)
        vel_xy = kin["com_vel"][:, :2]
        rel_td = swing.raibert_foothold(
            hip_xy, vel_xy, self._cmd_world(cmd, yaw), wz, self.gait.stance,
            p.raibert_gain, p.body_height,
        )
        xy = kin["com"][:, None, :2] + vel_xy[:, None] * t_left[..., None] + rel_td
        z = ground.plane_height(plane, xy) + robot.TOE_RADIUS
        return np.concatenate([xy, z[..., None]], -1)

    def _solve(
        self, state: RobotState, cmd: np.ndarray, kin: dict, footholds: np.ndarray,
        plane: np.ndarray, loaded: np.ndarray,
    ) -> None:
        """Run the MPC for every robot and update ``self.forces``."""
        t0 = time.perf_counter()
        p, n, N = self.params, self.num_envs, self.params.horizon
        rpy, yaw = kin["rpy"], kin["rpy"][:, 2]
        wz = cmd[:, 2]
        v_cmd = self._cmd_world(cmd, yaw)  # (n, 2)
        com = kin["com"]
        x0 = np.concatenate([rpy, com, state.base_ang_vel, kin["com_vel"]], -1)
        # Reference x_1..x_N: body parallel to the estimated ground at the set height,
        # moving at the command.
        t1 = self._t1
        x_ref = np.zeros((n, N, 12))
        x_ref[:, :, 0:2] = (p.slope_follow * ground.plane_roll_pitch(plane, yaw, p.max_slope))[:, None]
        x_ref[:, :, 2] = yaw[:, None] + wz[:, None] * t1
        xy_ref = com[:, None, :2] + v_cmd[:, None] * t1[:, None]  # (n, N, 2)
        x_ref[:, :, 3:5] = xy_ref
        z_ref = ground.plane_height(plane, xy_ref) + p.body_height + kin["com_arm"][:, None, 2]
        x_ref[:, :, 5] = z_ref
        x_ref[:, :, 8] = wz[:, None]
        x_ref[:, :, 9:11] = v_cmd[:, None]
        # Feet over the horizon: step 0 is the measured stance (loaded feet); a foot
        # loaded now stays put while the schedule keeps it down; any other stance foot
        # stands where its swing will put it (future touchdowns: neutral point).
        contact = self.gait.contact(self._t) | self.landing[:, None, None]  # (n, N, 4)
        contact[:, 0] = loaded
        still = np.logical_and.accumulate(contact & loaded[:, None], axis=1)
        later_xy = xy_ref[:, :, None] + self._rotate_rel(np.broadcast_to(yaw[:, None], (n, N))) + (
            v_cmd * self.gait.stance[:, None] / 2
        )[:, None, None]  # (n, N, 4, 2)
        swinging = ~loaded[:, None, :, None]  # not loaded now: its planned foothold
        planned_xy = np.where(swinging, footholds[:, None, :, :2], later_xy)
        planned_z = ground.plane_height(plane, planned_xy) + robot.TOE_RADIUS
        planned = np.concatenate([planned_xy, planned_z[..., None]], -1)
        feet = np.where(still[..., None], kin["feet"][:, None], planned)
        com_t = np.concatenate([xy_ref, z_ref[..., None]], -1)  # (n, N, 3)
        r = feet - com_t[:, :, None, :]  # (n, N, 4, 3)
        r[..., 2] -= robot.TOE_RADIUS  # forces act at the contact point, below the toe centre
        data = self.qp.build(x0, x_ref, r, contact)
        t_build = (time.perf_counter() - t0) / n
        for i in range(n):
            t_i = time.perf_counter()
            plan, _status = self.qp.solve_one(i, data)
            if plan is None:
                self._fallback(i, loaded[i])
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
        self, state: RobotState, kin: dict, loaded: np.ndarray, sched: np.ndarray,
        footholds: np.ndarray,
    ) -> np.ndarray:
        """(n, 12) joint torques: τ = -Jᵀ f for loaded legs, joint PD on the others."""
        p = self.params
        R = kin["R"]
        f_trunk = np.einsum("nji,nlj->nli", R, self.forces * loaded[..., None])
        tau_stance = swing.stance_torques(state.q, f_trunk)
        prog = self.gait.swing_progress()
        # Clear the higher end of the swing by the apex, not just their mean.
        apex = p.swing_height + 0.5 * np.abs(footholds[..., 2] - self.liftoff[..., 2])
        pos, dpos = swing.swing_curve(self.liftoff, footholds, prog, apex)
        vel = dpos / p.swing_time  # world [m/s]
        # Late touchdown (stance scheduled, no contact yet): keep reaching down.
        late = sched & ~loaded
        # (Landing: the gait is frozen, so time the reach from the landing's start.)
        elapsed = np.where(self.landing[:, None], self.stand_clock[:, None], self.gait.stance_elapsed())
        reach = np.minimum(p.reach_speed * elapsed, p.reach_depth)
        pos = np.where(late[..., None], footholds - reach[..., None] * _Z, pos)
        vel = np.where(late[..., None], -p.reach_speed * _Z, vel)
        # Never drive a toe down faster than the PD tracks: a target far below (a late
        # swing, a foothold lowered by a new ground estimate) slammed toes through the
        # heightfield's sheet.
        pos = swing.limit_drop(pos, kin["feet"], p.max_drop)
        # A caught toe pulls straight up out from under the face that holds it.
        up = self.caught[..., None]
        pos = np.where(up, kin["feet"] + p.caught_lift * _Z, pos)
        vel = np.where(up, 0.0, vel)
        origin = kin["origin"]
        target_hip = np.einsum("nji,nlj->nli", R, pos - origin[:, None]) - robot.HIP_OFFSETS
        # Toe velocity relative to the translating trunk, trunk axes. The body's angular
        # velocity is left out on purpose: feeding it back makes the heavy swing legs
        # counter-rotate against the light trunk, which excites roll.
        vel_trunk = np.einsum("nji,nlj->nli", R, vel - state.base_lin_vel[:, None])
        tau_swing = swing.joint_pd(state.q, state.dq, target_hip, vel_trunk, self.kp, self.kd)
        stance = np.repeat(loaded, 3, axis=1)  # (n, 12)
        return np.where(stance, tau_stance, tau_swing)
