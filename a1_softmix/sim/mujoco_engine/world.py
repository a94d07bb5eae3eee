"""One MuJoCo world: one shared MjModel (one A1 and the ground), one MjData per robot.

One MjData per robot keeps every robot's physics independent of which world or worker holds
it (no solver shared between robots), so the pool is bit-identical to one process. The
base is reported as PyBullet reports it: the trunk's centre of mass in its principal
inertia axes (``sim.urdf.trunk_inertial_frame``), world-frame velocities.
"""

from __future__ import annotations

import numpy as np

import mujoco

from a1_softmix import robot
from a1_softmix.sanity import COL
from a1_softmix.sim.mujoco_engine.model import build_model
from a1_softmix.sim.state import FOOT_CONTACT_N, RobotState
from a1_softmix.sim.urdf import trunk_inertial_frame


def _wxyz(q):
    return np.array([q[3], q[0], q[1], q[2]])


def _xyzw(q):
    return np.array([q[1], q[2], q[3], q[0]])


class MujocoWorld:
    """Robots ``global_ids`` of ``num_total``: the World protocol (sim/world.py) on MuJoCo."""

    engine = "mujoco"

    def __init__(self, global_ids, num_total, sim, terrain, actuator, spawn, half_extent):
        self.n = len(global_ids)
        self.spawn = spawn
        self.model = m = build_model(sim, terrain, half_extent, actuator.armature)
        self.data = [mujoco.MjData(m) for _ in range(self.n)]
        jid = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, n) for n in robot.JOINT_NAMES]
        self.qadr = m.jnt_qposadr[jid].copy()  # (12,) leg joints in qpos
        self.dadr = m.jnt_dofadr[jid].copy()  # (12,) leg joints in qvel / qfrc
        self.trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk")
        toe_bodies = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, n) for n in robot.TOE_LINK_NAMES]
        self.toe_body = np.array(toe_bodies)
        body_of_geom = m.geom_bodyid
        ground = np.array([m.geom(i).name.startswith("ground") for i in range(m.ngeom)])
        self.is_ground = ground
        # per geom: toe slot 0..3, -1 for the trunk, -2 for any other robot link
        slot = np.full(m.ngeom, -2)
        for s, b in enumerate(toe_bodies):
            slot[body_of_geom == b] = s
        slot[body_of_geom == self.trunk] = -1
        self.geom_slot = slot
        com, quat = trunk_inertial_frame()
        self.com = com  # trunk COM in the trunk link frame [m]
        self.inertial_quat = quat  # principal axes in the trunk link frame (x y z w)
        self.clamp = actuator.joint_speed_clamp  # None: no clamp; PyBullet's emulated otherwise
        self._damping = np.zeros(m.nv)  # the motor's back-EMF, set per robot and substep
        self._f6 = np.zeros(6)
        self._pending = None  # per-robot joint damping of the next step, or None

    # --- writing -------------------------------------------------------------------
    def reset_robots(self, idx, base_pos, base_quat, q, base_lin_vel=None, base_ang_vel=None):
        """Place robots ``idx`` (k,) with their COM at base_pos (k,3) [m], principal axes at
        base_quat (k,4) x y z w, joints q (k,12), base velocities (k,3) world frame or zero."""
        m = self.model
        qi = np.empty(4)
        mujoco.mju_negQuat(qi, _wxyz(self.inertial_quat))
        for k, i in enumerate(idx):
            d = self.data[i]
            mujoco.mj_resetData(m, d)
            qb = np.empty(4)
            mujoco.mju_mulQuat(qb, _wxyz(base_quat[k]), qi)  # link frame = inertial frame · offset⁻¹
            r = np.empty(9)
            mujoco.mju_quat2Mat(r, qb)
            r = r.reshape(3, 3)
            arm = r @ self.com
            d.qpos[0:3] = np.asarray(base_pos[k]) - arm
            d.qpos[3:7] = qb
            d.qpos[self.qadr] = q[k]
            lin = np.zeros(3) if base_lin_vel is None else np.asarray(base_lin_vel[k], float)
            ang = np.zeros(3) if base_ang_vel is None else np.asarray(base_ang_vel[k], float)
            d.qvel[0:3] = lin - np.cross(ang, arm)  # the link origin's velocity
            d.qvel[3:6] = r.T @ ang  # MuJoCo's free joint: angular velocity in the link frame
            mujoco.mj_forward(m, d)

    def apply_torques(self, tau: np.ndarray, damping: np.ndarray | None = None) -> None:
        """tau: (n, 12) [N·m] joint torques for the next step; damping: (n, 12) [N·m·s/rad] or
        None, joint damping the engine integrates implicitly over the step (a motor's back-EMF
        on its curve, sim/actuator.py)."""
        for d, t in zip(self.data, tau):
            d.qfrc_applied[self.dadr] = t
        self._pending = damping

    def step(self) -> None:
        m, dadr, clamp = self.model, self.dadr, self.clamp
        damp = self._pending
        for i, d in enumerate(self.data):
            if damp is not None:
                m.dof_damping[dadr] = damp[i]
            mujoco.mj_step(m, d)
            if clamp is not None:  # PyBullet's maxJointVelocity, after the step
                v = d.qvel[dadr]
                d.qvel[dadr] = np.clip(v, -clamp, clamp)
        if damp is not None:
            m.dof_damping[dadr] = 0.0

    # --- reading -------------------------------------------------------------------
    def read_joints(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Fill q, dq (n, 12) in place [rad, rad/s]."""
        qa, da = self.qadr, self.dadr
        for i, d in enumerate(self.data):
            q[i] = d.qpos[qa]
            dq[i] = d.qvel[da]

    def read_base(self, state: RobotState, sl: slice) -> None:
        """Fill the base pose (COM, principal axes) and world-frame velocities of state[sl]."""
        t = self.trunk
        pos, quat = state.base_pos[sl], state.base_quat[sl]
        lin, ang = state.base_lin_vel[sl], state.base_ang_vel[sl]
        qo = _wxyz(self.inertial_quat)
        qw = np.empty(4)
        for i, d in enumerate(self.data):
            r = d.xmat[t].reshape(3, 3)
            pos[i] = d.xipos[t]
            mujoco.mju_mulQuat(qw, d.xquat[t], qo)
            quat[i] = _xyzw(qw)
            w = r @ d.qvel[3:6]
            ang[i] = w
            lin[i] = d.qvel[0:3] + np.cross(w, d.xipos[t] - d.xpos[t])

    def _contacts(self, d):
        """Robot-ground contacts of one robot: (slots (c,), forces on the robot (c, 3) world
        axes [N], contact ids (c,))."""
        nc = d.ncon
        if nc == 0:
            return np.zeros(0, int), np.zeros((0, 3)), np.zeros(0, int)
        con = d.contact
        g = con.geom[:nc]
        robot_first = ~self.is_ground[g[:, 0]]
        rgeom = np.where(robot_first, g[:, 0], g[:, 1])
        f = np.empty((nc, 3))
        for c in range(nc):
            mujoco.mj_contactForce(self.model, d, c, self._f6)
            f[c] = self._f6[:3]
        frame = con.frame[:nc].reshape(nc, 3, 3)  # rows: normal (geom1 -> geom2), tangents
        world = np.einsum("cij,ci->cj", frame, f)  # the force geom1 exerts on geom2
        world = np.where(robot_first[:, None], -world, world)
        return self.geom_slot[rgeom], world, np.arange(nc)

    def read_contacts(self, foot_force: np.ndarray, trunk_contact: np.ndarray) -> None:
        """Fill foot_force (n, 4, 3) [N, world axes] and trunk_contact (n,) bool in place."""
        foot_force[:] = 0.0
        trunk_contact[:] = False
        for i, d in enumerate(self.data):
            slots, f, _ = self._contacts(d)
            for s in range(robot.NUM_LEGS):
                on = slots == s
                if on.any():
                    foot_force[i, s] = f[on].sum(axis=0)
            trunk_contact[i] = bool((slots == -1).any())

    def read_sanity(self, rows: np.ndarray) -> None:
        """Fill the per-step columns of ``sanity.FIELDS`` that the world knows (as the PyBullet
        world does): pose, mechanical energy (rotor energy included), the deepest ground
        contact, the toes' contact-point speed in stance, the contacts not on a toe."""
        m = self.model
        v6 = np.zeros(6)
        for i, d in enumerate(self.data):
            mujoco.mj_energyPos(m, d)
            mujoco.mj_energyVel(m, d)
            rows[i, COL["energy"]] = float(d.energy[0] + d.energy[1])
            rows[i, COL["x"]], rows[i, COL["y"]] = d.xipos[self.trunk, 0], d.xipos[self.trunk, 1]
            slots, f, ids = self._contacts(d)
            nc = len(ids)
            dist = d.contact.dist[:nc]
            rows[i, COL["penetration"]] = float(max(0.0, -dist.min())) if nc else 0.0
            slip, stance = 0.0, 0
            for s in range(robot.NUM_LEGS):
                on = np.flatnonzero(slots == s)
                if len(on) == 0 or np.linalg.norm(f[on].sum(axis=0)) <= FOOT_CONTACT_N:
                    continue
                c = on[np.argmin(dist[on])]  # the deepest point of this toe
                b = self.toe_body[s]
                mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, int(b), v6, 0)
                vc = v6[3:] + np.cross(v6[:3], d.contact.pos[c] - d.xpos[b])
                slip += float(np.hypot(vc[0], vc[1]))
                stance += 1
            rows[i, COL["slip_sum"]] = slip
            rows[i, COL["stance"]] = stance
            rows[i, COL["contacts"]] = nc
            rows[i, COL["nontoe"]] = int((slots < 0).sum())

    def mass_matrix(self, i: int = 0) -> np.ndarray:
        """(12, 12) joint-space mass matrix of robot i at its current pose [kg·m²] (armature
        included), in robot joint order."""
        m, d = self.model, self.data[i]
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_forward(m, d)  # derived quantities only: the next step recomputes them
        mujoco.mj_fullM(m, d, full)
        return full[np.ix_(self.dadr, self.dadr)]

    def close(self) -> None:
        self.data = []
