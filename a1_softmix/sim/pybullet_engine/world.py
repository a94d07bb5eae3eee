"""One PyBullet world (a DIRECT client) holding many A1 robots on one ground."""

from __future__ import annotations

import numpy as np

from a1_softmix import robot
from a1_softmix.rotations import rotate_inverse
from a1_softmix.sanity import COL
from a1_softmix.sim.pybullet_engine import ground as ground_mod
from a1_softmix.sim.pybullet_engine import rotors
from a1_softmix.sim.pybullet_engine.bullet import pb, pybullet_data
from a1_softmix.sim.state import FOOT_CONTACT_N, RobotState


class PyBulletWorld:
    """Robots ``global_ids`` of ``num_total`` in one PyBullet client: the World protocol
    (sim/world.py) on PyBullet.

    Every method works on all robots of the world at once; arrays are indexed by the
    robot's position in ``global_ids``.
    """

    engine = "pybullet"
    steps_robots_alone = False  # one client's solver and broadphase serve all its robots

    def __init__(self, global_ids, num_total, sim, terrain, actuator, spawn, half_extent):
        """actuator (sim/actuator.py): its ``joint_speed_clamp`` [rad/s] becomes PyBullet's
        maxJointVelocity. Bullet keeps one such value per multibody: it clamps every joint of
        the robot, and each component of the trunk's linear [m/s] and angular [rad/s]
        velocity, at it (an A1's trunk reaches neither 21 m/s nor 21 rad/s). Its ``armature``
        [kg·m²] is built as geared rotor links (rotors.py), which turn GEAR times as fast as
        their joints, so the clamp is raised by GEAR for them."""
        self.n = len(global_ids)
        self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        pb.setGravity(0, 0, -robot.GRAVITY, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=sim.dt,
            numSolverIterations=sim.solver_iterations,
            # A residual-based early exit couples the robots of one world (it stops on
            # the world's total residual); always iterate fully so each robot's physics
            # is the same whichever world holds it.
            solverResidualThreshold=0.0,
            deterministicOverlappingPairs=1,
            enableConeFriction=int(sim.cone_friction),
            physicsClientId=c,
        )
        self.spawn = spawn
        self.ground = ground_mod.build_ground(c, terrain, half_extent)
        self.armature = armature = actuator.armature
        clamp = actuator.joint_speed_clamp
        max_joint_speed = None if clamp is None else clamp * (rotors.GEAR if armature > 0 else 1.0)
        self.bodies: list[int] = []
        urdf = rotors.rotor_urdf(float(armature)) if armature > 0 else robot.URDF
        for xy in self.spawn:
            b = pb.loadURDF(
                urdf,
                [xy[0], xy[1], robot.STANDING_HEIGHT],
                flags=pb.URDF_USE_INERTIA_FROM_FILE | (0 if sim.visual_shapes else pb.URDF_IGNORE_VISUAL_SHAPES),
                physicsClientId=c,
            )
            self.bodies.append(b)
        self._find_ids(self.bodies[0])
        self.dt = float(sim.dt)
        # the damping's explicit step (apply_torques): each joint's inertia at the standing pose
        # [kg·m²], and the last step's start speeds [rad/s] and torques [N·m]
        self.joint_inertia = np.diag(self._mass_matrix_at(self.bodies[0], robot.DEFAULT_JOINT_POS))
        self._gain = self.dt / self.joint_inertia  # (12,) [rad/s per N·m] of one step
        self._dq_last = np.zeros((self.n, 12))
        self._tau_last = np.zeros((self.n, 12))
        self._damped_at = np.zeros((self.n, 12))  # the speeds the last step's damping took [rad/s]
        for b in self.bodies:
            for link in range(-1, pb.getNumJoints(b, physicsClientId=c)):
                pb.setCollisionFilterGroupMask(
                    b, link, ground_mod.ROBOT_GROUP, ground_mod.ROBOT_MASK, physicsClientId=c
                )
            if max_joint_speed is not None:
                pb.changeDynamics(b, -1, maxJointVelocity=float(max_joint_speed), physicsClientId=c)
            if armature > 0:
                rotors.gear_rotors(c, b)
            # Disable the default velocity motors so torque control is pure.
            pb.setJointMotorControlArray(
                b, self.joint_ids, pb.VELOCITY_CONTROL, forces=[0.0] * 12, physicsClientId=c
            )

    def _find_ids(self, body: int) -> None:
        names = {}
        for j in range(pb.getNumJoints(body, physicsClientId=self.client)):
            info = pb.getJointInfo(body, j, physicsClientId=self.client)
            names[info[1].decode()] = j
            names[info[12].decode()] = j  # child link name -> link index
        self.joint_ids = [names[n] for n in robot.JOINT_NAMES]
        self.rotor_ids = [names[f"{rotors.rotor_name(n)}_joint"] for n in robot.JOINT_NAMES
                          if f"{rotors.rotor_name(n)}_joint" in names]
        self.toe_ids = [names[n] for n in robot.TOE_LINK_NAMES]
        self._toe_slot = {link: i for i, link in enumerate(self.toe_ids)}

    # --- writing -------------------------------------------------------------------
    def reset_robots(self, idx, base_pos, base_quat, q, base_lin_vel=None, base_ang_vel=None):
        """Place robots ``idx`` (k,) at base_pos (k,3) [m], base_quat (k,4), joints q (k,12)."""
        c = self.client
        for k, i in enumerate(idx):
            b = self.bodies[i]
            pb.resetBasePositionAndOrientation(b, base_pos[k], base_quat[k], physicsClientId=c)
            lin = [0, 0, 0] if base_lin_vel is None else base_lin_vel[k]
            ang = [0, 0, 0] if base_ang_vel is None else base_ang_vel[k]
            pb.resetBaseVelocity(b, lin, ang, physicsClientId=c)
            pb.resetJointStatesMultiDof(
                b,
                self.joint_ids,
                targetValues=[[v] for v in q[k]],
                targetVelocities=[[0.0]] * 12,
                physicsClientId=c,
            )
            for r in self.rotor_ids:  # a rotor keeps GEAR x its joint's old speed otherwise
                pb.resetJointState(b, r, 0.0, 0.0, physicsClientId=c)
        at_rest = np.asarray(idx, dtype=int)  # no acceleration to extrapolate
        self._dq_last[at_rest] = 0.0
        self._tau_last[at_rest] = 0.0

    def apply_torques(self, tau: np.ndarray, damping: np.ndarray | None = None) -> None:
        """tau: (n, 12) [N·m], already clipped to the limits; damping (n, 12) [N·m·s/rad].

        Bullet has no implicit joint damping, so the damping is applied explicitly, at the speed
        the joint is predicted to end the step with. The last step's acceleration, corrected
        for the change of torque through the joint's inertia I, is carried on, and the damping
        solved for implicitly:
            ω_end = (2ω - ω_last + (dt/I)(τ - τ_last)) / (1 + b dt/I).
        A back-EMF taken at the start speed leaves the motor off its curve by b Δω for the
        whole step (sim/actuator.py); the prediction leaves what the rest of the body changes."""
        c, ids, mode = self.client, self.joint_ids, pb.TORQUE_CONTROL
        if damping is not None:
            dq = np.empty((self.n, 12))
            self.read_joints(np.empty((self.n, 12)), dq)
            gain = self._gain
            self._damped_at = (2.0 * dq - self._dq_last + gain * (tau - self._tau_last)) / (1.0 + damping * gain)
            self._dq_last = dq
            tau = tau - damping * self._damped_at
            self._tau_last = tau
        for b, t in zip(self.bodies, tau.tolist()):
            pb.setJointMotorControlArray(b, ids, mode, forces=t, physicsClientId=c)

    def step(self) -> None:
        pb.stepSimulation(physicsClientId=self.client)

    def damping_speeds(self, dq: np.ndarray) -> np.ndarray:
        """The speeds apply_torques predicted and took the damping at (dq is not used)."""
        return self._damped_at

    # --- reading -------------------------------------------------------------------
    def read_joints(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Fill q, dq (n, 12) in place [rad, rad/s]."""
        c, ids = self.client, self.joint_ids
        for i, b in enumerate(self.bodies):
            js = pb.getJointStates(b, ids, physicsClientId=c)
            q[i] = [s[0] for s in js]
            dq[i] = [s[1] for s in js]

    def read_unclamped_speed(self, out: np.ndarray) -> None:
        """Fill out (n,): each robot's fastest |joint speed| [rad/s]. Bullet clamps inside its
        step and exposes nothing before it, so this is the clamped speed (sanity.py marks the
        steps that sit at the clamp)."""
        q, dq = np.empty((self.n, 12)), np.empty((self.n, 12))
        self.read_joints(q, dq)
        out[:] = np.abs(dq).max(axis=1)

    def read_base(self, state: RobotState, sl: slice) -> None:
        """Fill the base pose and world-frame velocities of state[sl] (one row per body)."""
        c = self.client
        poses = [pb.getBasePositionAndOrientation(b, physicsClientId=c) for b in self.bodies]
        vels = [pb.getBaseVelocity(b, physicsClientId=c) for b in self.bodies]
        state.base_pos[sl] = [p for p, _ in poses]
        state.base_quat[sl] = [q for _, q in poses]
        state.base_lin_vel[sl] = [v for v, _ in vels]
        state.base_ang_vel[sl] = [w for _, w in vels]

    def read_contacts(self, foot_force: np.ndarray, trunk_contact: np.ndarray) -> None:
        """Fill foot_force (n, 4, 3) [N, world axes] and trunk_contact (n,) bool in place."""
        c, slot = self.client, self._toe_slot
        foot_force[:] = 0.0
        trunk_contact[:] = False
        for i, b in enumerate(self.bodies):
            toes = {}  # toe slot -> [fx, fy, fz]: plain floats, summed in numpy's order
            for cp in pb.getContactPoints(bodyA=b, physicsClientId=c):
                link = cp[3]
                if link == -1:
                    trunk_contact[i] = True
                    continue
                s = slot.get(link)
                if s is None:
                    continue
                # Force on the robot: normal (on B, pointing to A) plus both frictions.
                fn, n, f1, d1, f2, d2 = cp[9], cp[7], cp[10], cp[11], cp[12], cp[13]
                acc = toes.setdefault(s, [0.0, 0.0, 0.0])
                for k in range(3):
                    acc[k] += fn * n[k] + f1 * d1[k] + f2 * d2[k]
            for s, acc in toes.items():
                foot_force[i, s] = acc

    def read_sanity(self, rows: np.ndarray) -> None:
        """Fill the per-step columns of ``sanity.FIELDS`` (rows: (n, F)) that the world knows.

        Pose, mechanical energy (½ m v² + ½ ωᵀIω + m g z over the trunk and every link),
        the deepest ground contact, the horizontal speed of each toe's contact point in
        stance, and the ground contacts that are not on a toe. Evaluation only: it reads
        every link's state, which training does not need.
        """
        c = self.client
        if not hasattr(self, "_mass"):
            links = range(-1, pb.getNumJoints(self.bodies[0], physicsClientId=c))
            dyn = [pb.getDynamicsInfo(self.bodies[0], j, physicsClientId=c) for j in links]
            self._mass = np.array([d[0] for d in dyn])  # (L,) [kg], trunk first
            self._inertia = np.array([d[2] for d in dyn])  # (L, 3) principal [kg m²]
            self._links = list(range(len(dyn) - 1))
        toes = self._toe_slot
        for i, b in enumerate(self.bodies):
            pos, quat = pb.getBasePositionAndOrientation(b, physicsClientId=c)
            lin, ang = pb.getBaseVelocity(b, physicsClientId=c)
            # computeForwardKinematics: without it the link poses are a substep old
            ls = pb.getLinkStates(b, self._links, computeLinkVelocity=1, computeForwardKinematics=1,
                                  physicsClientId=c)
            p = np.array([pos, *[s[0] for s in ls]])
            q = np.array([quat, *[s[1] for s in ls]])
            v = np.array([lin, *[s[6] for s in ls]])
            w = np.array([ang, *[s[7] for s in ls]])
            w_local = rotate_inverse(q, w)
            rows[i, COL["energy"]] = float(
                0.5 * (self._mass * (v**2).sum(1)).sum() + 0.5 * (self._inertia * w_local**2).sum()
                + robot.GRAVITY * (self._mass * p[:, 2]).sum()
            )
            rows[i, COL["x"]], rows[i, COL["y"]] = pos[0], pos[1]
            deepest, nontoe, toe_point, toe_push = 0.0, 0, {}, {}
            cps = pb.getContactPoints(bodyA=b, physicsClientId=c)
            for cp in cps:
                deepest = min(deepest, cp[8])
                link = cp[3]
                if link in toes:
                    toe_push[link] = toe_push.get(link, 0.0) + cp[9]
                    if link not in toe_point or cp[8] < toe_point[link][8]:
                        toe_point[link] = cp
                else:
                    nontoe += 1
            slip, stance = 0.0, 0
            for link, cp in toe_point.items():
                if toe_push[link] <= FOOT_CONTACT_N:  # grazing, not standing on it
                    continue
                k = link + 1  # row of this link in p, v, w
                vc = v[k] + np.cross(w[k], np.asarray(cp[5]) - p[k])  # contact point on the toe
                slip += float(np.hypot(vc[0], vc[1]))
                stance += 1
            rows[i, COL["penetration"]] = -deepest
            rows[i, COL["slip_sum"]] = slip
            rows[i, COL["stance"]] = stance
            rows[i, COL["contacts"]] = len(cps)
            rows[i, COL["nontoe"]] = nontoe

    def camera_image(self, i: int, yaw: float, width: int, height: int, distance: float = 1.2,
                     pitch: float = -20.0) -> np.ndarray:
        """(height, width, 3) uint8 picture of robot i with PyBullet's CPU renderer."""
        c = self.client
        target, _ = pb.getBasePositionAndOrientation(self.bodies[i], physicsClientId=c)
        view = pb.computeViewMatrixFromYawPitchRoll(cameraTargetPosition=list(target), distance=distance, yaw=yaw,
                                                    pitch=pitch, roll=0.0, upAxisIndex=2, physicsClientId=c)
        proj = pb.computeProjectionMatrixFOV(fov=60.0, aspect=width / height, nearVal=0.05, farVal=20.0,
                                             physicsClientId=c)
        _, _, rgba, _, _ = pb.getCameraImage(width, height, view, proj, renderer=pb.ER_TINY_RENDERER,
                                             physicsClientId=c)
        return np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]

    def mass_matrix(self, i: int = 0, full: bool = False) -> np.ndarray:
        """(12, 12) joint-space mass matrix of robot i at its current pose [kg·m²], in robot
        joint order, PyBullet's own (calculateMassMatrix); the geared rotors add their
        armature to the diagonal (rotors.py), which is how their inertia reaches a joint.
        full: (18, 18), the floating base's 6 coordinates first."""
        return self._mass_matrix_at(self.bodies[i], None, full)

    def _mass_matrix_at(self, b: int, q: np.ndarray | None, full: bool = False) -> np.ndarray:
        """mass_matrix of body b with its leg joints at q (12,) [rad] (None: where they are)."""
        c = self.client
        movable = [j for j in range(pb.getNumJoints(b, physicsClientId=c))
                   if pb.getJointInfo(b, j, physicsClientId=c)[2] != pb.JOINT_FIXED]
        pos = {j: pb.getJointState(b, j, physicsClientId=c)[0] for j in movable}
        if q is not None:
            pos.update(zip(self.joint_ids, np.asarray(q, dtype=float).tolist()))
        mat = np.array(pb.calculateMassMatrix(b, [pos[j] for j in movable], physicsClientId=c))
        dof = [6 + movable.index(j) for j in self.joint_ids]  # 6 base coordinates first
        sel = list(range(6)) + dof if full else dof
        m = mat[np.ix_(sel, sel)]
        if self.armature > 0:  # the rotor links' own entries hold armature / GEAR²
            m[-12:, -12:] += self.armature * np.eye(12)
        return m

    def close(self) -> None:
        if pb.isConnected(self.client):
            pb.disconnect(self.client)

