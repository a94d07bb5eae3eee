"""One MuJoCo world: one MjModel (one A1 and the ground) and one state row per robot, all
robots stepped by one ``mujoco.rollout`` call per physics step.

Each robot is stepped on its own (no solver shared between robots), so a robot's physics
does not depend on which world or worker holds it and the pool is bit-identical to one
process. Torques and the motor's back-EMF damping go in through ctrl (mujoco_engine/model.py).
The base is reported as PyBullet reports it: the trunk's centre of mass in its principal
inertia axes (``sim.urdf.trunk_inertial_frame``), world-frame velocities.
"""

from __future__ import annotations

import numpy as np

import mujoco
from mujoco import rollout

from a1_softmix import robot
from a1_softmix.rotations import cross, quat_mul, rotate
from a1_softmix.sanity import COL
from a1_softmix.sim.mujoco_engine.model import build_model
from a1_softmix.sim.state import FOOT_CONTACT_N, RobotState
from a1_softmix.sim.urdf import trunk_inertial_frame

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS  # what a robot's row holds (time, qpos, qvel, ...)
CTRL = mujoco.mjtState.mjSTATE_CTRL


class MujocoWorld:
    """Robots ``global_ids`` of ``num_total``: the World protocol (sim/world.py) on MuJoCo."""

    engine = "mujoco"
    steps_robots_alone = True  # one rollout row per robot

    def __init__(self, global_ids, num_total, sim, terrain, actuator, spawn, half_extent):
        self.n = n = len(global_ids)
        self.spawn = spawn
        self.model = m = build_model(sim, terrain, half_extent, actuator.armature, actuator.back_emf)
        self.scratch = mujoco.MjData(m)  # reads a robot's row when contacts are asked for
        # rollout's unchecked call takes one model per robot (the same one here) and one
        # MjData per thread (one: the pool's workers already take the cores)
        self._models, self._datas = [m] * n, [mujoco.MjData(m)]
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) for name in robot.JOINT_NAMES]
        self.qadr = m.jnt_qposadr[jid].copy()  # (12,) leg joints in qpos
        self.dadr = m.jnt_dofadr[jid].copy()  # (12,) leg joints in qvel
        self.nstate = mujoco.mj_stateSize(m, STATE)
        self._qpos0, self._qvel0 = 1, 1 + m.nq  # columns of qpos and qvel in a state row (after time)
        self.state = np.zeros((n, self.nstate))  # the truth: one row per robot
        d0 = mujoco.MjData(m)
        for i in range(n):  # the model's default pose at each spawn point until reset_robots
            d0.qpos[0:2] = spawn[i]
            mujoco.mj_getState(m, d0, self.state[i], STATE)
        self.ctrl = np.zeros((n, 1, m.nu))
        self._out = np.zeros((n, 1, self.nstate))
        self._sensor = np.zeros((n, 1, m.nsensordata))
        self.trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        toe_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name) for name in robot.TOE_LINK_NAMES]
        self.toe_body = np.array(toe_bodies)
        self.is_ground = np.array([m.geom(i).name.startswith("ground") for i in range(m.ngeom)])
        # per geom: toe slot 0..3, -1 for the trunk, -2 for any other robot link
        slot = np.full(m.ngeom, -2)
        for s, b in enumerate(toe_bodies):
            slot[m.geom_bodyid == b] = s
        slot[m.geom_bodyid == self.trunk] = -1
        self.geom_slot = slot
        self.com, quat = trunk_inertial_frame()  # trunk COM [m] and principal axes in its link frame
        self.inertial_quat = quat  # x y z w
        self.inertial_quat_inv = quat * np.array([-1.0, -1.0, -1.0, 1.0])
        self.clamp = actuator.joint_speed_clamp  # [rad/s] PyBullet's maxJointVelocity, emulated
        self._f6 = np.zeros(6)
        self._unclamped = np.zeros(n)

    # --- state rows ----------------------------------------------------------------------
    def _qpos(self) -> np.ndarray:
        return self.state[:, self._qpos0 : self._qpos0 + self.model.nq]

    def _qvel(self) -> np.ndarray:
        return self.state[:, self._qvel0 : self._qvel0 + self.model.nv]

    def _load(self, i: int) -> mujoco.MjData:
        """The scratch MjData at robot i's state, with positions, contacts and forces computed."""
        d = self.scratch
        mujoco.mj_setState(self.model, d, self.state[i], STATE)
        d.ctrl[:] = self.ctrl[i, 0]
        mujoco.mj_forward(self.model, d)
        return d

    # --- writing -------------------------------------------------------------------
    def reset_robots(self, idx, base_pos, base_quat, q, base_lin_vel=None, base_ang_vel=None):
        """Place robots ``idx`` (k,) with their COM at base_pos (k,3) [m], principal axes at
        base_quat (k,4) x y z w, joints q (k,12), base velocities (k,3) world frame or zero."""
        m, d = self.model, self.scratch
        for k, i in enumerate(idx):
            mujoco.mj_resetData(m, d)
            link = quat_mul(np.asarray(base_quat[k], float), self.inertial_quat_inv)  # link frame
            arm = rotate(link, self.com)
            d.qpos[0:3] = np.asarray(base_pos[k]) - arm
            d.qpos[3:7] = [link[3], link[0], link[1], link[2]]  # MuJoCo's w x y z
            d.qpos[self.qadr] = q[k]
            lin = np.zeros(3) if base_lin_vel is None else np.asarray(base_lin_vel[k], float)
            ang = np.zeros(3) if base_ang_vel is None else np.asarray(base_ang_vel[k], float)
            d.qvel[0:3] = lin - cross(ang, arm)  # the link origin's velocity
            d.qvel[3:6] = rotate(link * np.array([-1.0, -1.0, -1.0, 1.0]), ang)  # free joint: link axes
            mujoco.mj_getState(m, d, self.state[i], STATE)
            self.ctrl[i] = 0.0
            self._sensor[i] = 0.0  # no contact solved yet

    def apply_torques(self, tau: np.ndarray, damping: np.ndarray | None = None) -> None:
        """tau: (n, 12) [N·m] joint torques for the next step; damping: (n, 12) [N·m·s/rad] or
        None, joint damping the engine integrates implicitly over the step (a motor's back-EMF
        on its curve, sim/actuator.py)."""
        self.ctrl[:, 0, :12] = tau
        self.ctrl[:, 0, 12:] = 0.0 if damping is None else damping

    def step(self) -> None:
        rollout.rollout(self._models, self._datas, self.state, self.ctrl, control_spec=CTRL, nstep=1,
                        skip_checks=True, state=self._out, sensordata=self._sensor)
        self.state[:] = self._out[:, 0]
        v = self.state[:, self._qvel0 + self.dadr]
        self._unclamped = np.abs(v).max(axis=1)
        if self.clamp is not None:  # PyBullet's maxJointVelocity: Bullet clamps the speed
            held = np.clip(v, -self.clamp, self.clamp)  # before it integrates the positions,
            self.state[:, self._qvel0 + self.dadr] = held  # so the step moves at the held speed
            self.state[:, self._qpos0 + self.qadr] -= self.model.opt.timestep * (v - held)

    def damping_speeds(self, dq: np.ndarray) -> np.ndarray:
        """The back-EMF actuator is integrated implicitly (implicitfast): at the end speeds dq."""
        return dq

    # --- reading -------------------------------------------------------------------
    def read_unclamped_speed(self, out: np.ndarray) -> None:
        """Fill out (n,): each robot's fastest |joint speed| of the last step before the clamp."""
        out[:] = self._unclamped

    def read_joints(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Fill q, dq (n, 12) in place [rad, rad/s]."""
        q[:] = self.state[:, self._qpos0 + self.qadr]
        dq[:] = self.state[:, self._qvel0 + self.dadr]

    def read_base(self, state: RobotState, sl: slice) -> None:
        """Fill the base pose (COM, principal axes) and world-frame velocities of state[sl]."""
        qpos, qvel = self._qpos(), self._qvel()
        link = qpos[:, [4, 5, 6, 3]]  # x y z w
        arm = rotate(link, np.broadcast_to(self.com, (self.n, 3)))
        w = rotate(link, qvel[:, 3:6])
        state.base_pos[sl] = qpos[:, 0:3] + arm
        state.base_quat[sl] = quat_mul(link, np.broadcast_to(self.inertial_quat, (self.n, 4)))
        state.base_ang_vel[sl] = w
        state.base_lin_vel[sl] = qvel[:, 0:3] + cross(w, arm)

    def _contacts(self, d):
        """Robot-ground contacts in d, for the sanity figures: (slots (c,), forces on the robot
        (c, 3) world axes [N], normal forces (c,) [N])."""
        nc = d.ncon
        if nc == 0:
            return np.zeros(0, int), np.zeros((0, 3)), np.zeros(0)
        g = d.contact.geom[:nc]
        robot_first = ~self.is_ground[g[:, 0]]
        rgeom = np.where(robot_first, g[:, 0], g[:, 1])
        f = np.empty((nc, 3))
        for c in range(nc):
            mujoco.mj_contactForce(self.model, d, c, self._f6)
            f[c] = self._f6[:3]
        frame = d.contact.frame[:nc].reshape(nc, 3, 3)  # rows: normal (geom1 -> geom2), tangents
        world = np.einsum("cij,ci->cj", frame, f)  # the force geom1 exerts on geom2
        world = np.where(robot_first[:, None], -world, world)
        return self.geom_slot[rgeom], world, f[:, 0]

    def read_contacts(self, foot_force: np.ndarray, trunk_contact: np.ndarray) -> None:
        """Fill foot_force (n, 4, 3) [N, world axes, on the robot] and trunk_contact (n,) bool in
        place, from the contact sensors of the last step (mujoco_engine/model.py): computed at
        the step's start, as PyBullet reports the contacts its last step solved."""
        toes = self._sensor[:, 0, : 4 * robot.NUM_LEGS].reshape(self.n, robot.NUM_LEGS, 4)
        foot_force[:] = -toes[..., 1:]  # the sensor gives the toe's force on the ground
        trunk_contact[:] = self._sensor[:, 0, 4 * robot.NUM_LEGS] > 0

    def read_sanity(self, rows: np.ndarray) -> None:
        """Fill the per-step columns of ``sanity.FIELDS`` that the world knows, as the PyBullet
        world does: pose, mechanical energy (rotor energy included), the deepest ground
        contact, the toes' contact-point speed in stance, the contacts not on a toe."""
        m = self.model
        v6 = np.zeros(6)
        for i in range(self.n):
            d = self._load(i)
            mujoco.mj_energyPos(m, d)
            mujoco.mj_energyVel(m, d)
            rows[i, COL["energy"]] = float(d.energy[0] + d.energy[1])
            rows[i, COL["x"]], rows[i, COL["y"]] = d.xipos[self.trunk, 0], d.xipos[self.trunk, 1]
            slots, _, fn = self._contacts(d)
            nc = len(slots)
            dist = d.contact.dist[:nc]
            rows[i, COL["penetration"]] = float(max(0.0, -dist.min())) if nc else 0.0
            slip, stance = 0.0, 0
            for s in range(robot.NUM_LEGS):
                on = np.flatnonzero(slots == s)
                if len(on) == 0 or fn[on].sum() <= FOOT_CONTACT_N:  # grazing, not standing on it
                    continue
                c = on[np.argmin(dist[on])]  # the deepest point of this toe
                b = int(self.toe_body[s])
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, v6, 0)
                vc = v6[3:] + cross(v6[:3], d.contact.pos[c] - d.xpos[b])
                slip += float(np.hypot(vc[0], vc[1]))
                stance += 1
            rows[i, COL["slip_sum"]] = slip
            rows[i, COL["stance"]] = stance
            rows[i, COL["contacts"]] = nc
            rows[i, COL["nontoe"]] = int((slots < 0).sum())

    def camera_image(self, i: int, yaw: float, width: int, height: int, distance: float = 1.2,
                     pitch: float = -20.0) -> np.ndarray:
        """(height, width, 3) uint8 picture of robot i with MuJoCo's offscreen renderer; it needs
        an OpenGL context (MUJOCO_GL=egl or osmesa on a headless machine)."""
        try:
            renderer = mujoco.Renderer(self.model, height=height, width=width)
        except Exception as e:  # noqa: BLE001 - no GL context: one line, not a traceback
            from a1_softmix.errors import ConfigError

            raise ConfigError(f"env.sim.engine=mujoco: MuJoCo cannot render here ({type(e).__name__}: {e}); "
                              "render with env.sim.engine=pybullet, or set MUJOCO_GL=egl or osmesa") from None
        d = self._load(i)
        cam = mujoco.MjvCamera()
        # PyBullet's yaw 0 looks along +y, MuJoCo's azimuth 0 along +x
        cam.lookat[:], cam.distance, cam.azimuth, cam.elevation = d.xipos[self.trunk], distance, yaw + 90.0, pitch
        renderer.update_scene(d, camera=cam)
        img = renderer.render()
        renderer.close()
        return img

    def mass_matrix(self, i: int = 0, full: bool = False) -> np.ndarray:
        """(12, 12) joint-space mass matrix of robot i at its current pose [kg·m²] (armature
        included), in robot joint order; full: (18, 18), the free base's 6 coordinates first."""
        m, d = self.model, self._load(i)
        mat = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, mat)
        dof = np.r_[np.arange(6), self.dadr] if full else self.dadr
        return mat[np.ix_(dof, dof)]

    def close(self) -> None:
        self.state = self.state[:0]
