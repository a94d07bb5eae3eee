"""Build the MuJoCo model of one world: pybullet_data's a1/a1.urdf read by MuJoCo's own URDF
parser, a free trunk joint, and the paper's ground (plane, or heightfield from
``terrain.surface_heights``). No model file is written by hand.

Contact choices (conf/env/default.yaml ``env.sim.mujoco`` names the measurement of each):
- friction: PyBullet multiplies the two bodies' coefficients (toe 0.5 x ground 10 = 5),
  MuJoCo would take the larger of two geoms': every robot-ground pair gets the product;
- the elliptic friction cone: MuJoCo's pyramidal cone is about 50x softer at mu = 5;
- contact time constant ``solref_timeconst``: 2 physics steps gives PyBullet's penetration.
Robots collide with the ground only, as in PyBullet: one explicit contact pair per robot geom
and ground part, and no other collision (every contype and conaffinity 0). The same contacts
as contype/conaffinity filtering, bit for bit, without the broad phase over all 23 bodies
(a step 20.0 -> 17.5 us; docs/speed.md, "MuJoCo").
"""

from __future__ import annotations

import functools
import re

import numpy as np

from a1_softmix import robot
from a1_softmix.sim import terrain as terrain_mod
from a1_softmix.sim.urdf import urdf_path

import mujoco

PYBULLET_LINK_FRICTION = 0.5  # PyBullet's lateral friction of every A1 link (the URDF sets none)
HFIELD_BASE = 0.1  # depth of the heightfield's solid base below its lowest point [m]


@functools.lru_cache(maxsize=None)
def _urdf_text() -> str:
    text = open(urdf_path()).read()
    text = re.sub(r"<visual>.*?</visual>", "", text, flags=re.S)  # meshes are for rendering only
    # fusestatic off keeps the toe links as bodies; the URDF's inertias are taken as they are
    compiler = '<mujoco><compiler fusestatic="false" discardvisual="true" inertiafromgeom="false"/></mujoco>'
    return re.sub(r"(<robot[^>]*>)", r"\1" + compiler, text, count=1)


def robot_spec() -> "mujoco.MjSpec":
    """One A1 as an MjSpec: the URDF's bodies, joints, masses, inertias and collision shapes,
    with a free joint on the trunk."""
    spec = mujoco.MjSpec.from_string(_urdf_text())
    spec.body("trunk").add_freejoint(name="base")
    return spec


def build_model(sim, terrain: terrain_mod.TerrainConfig, half_extent: float, armature: float,
                back_emf: bool = True):
    """MjModel of one A1 on the ground of ``terrain``, with the solver settings of ``sim.mujoco``.

    half_extent [m]: half the side of the square the robots spawn in; a heightfield covers it
    plus ``terrain.margin``. armature [kg·m²]: rotor inertia added to every leg joint.
    back_emf: the actuator model damps the joints through ctrl (``Actuator.back_emf``), which
    needs the implicit integrator.
    """
    mj = sim.mujoco
    spec = robot_spec()
    opt = spec.option
    opt.timestep = float(sim.dt)
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC if mj.cone == "elliptic" else mujoco.mjtCone.mjCONE_PYRAMIDAL
    opt.impratio = float(mj.impratio)
    # implicitfast integrates the motor's back-EMF (a velocity gain, sim/actuator.py) implicitly.
    # With nothing damped it computes what Euler does (positions within 1e-5 rad over 1 s,
    # tests/test_engines.py) at 1.17 times the cost, so Euler then.
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST if back_emf else mujoco.mjtIntegrator.mjINT_EULER
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.iterations = int(mj.iterations)
    opt.gravity = [0.0, 0.0, -robot.GRAVITY]
    # no silent reset of a robot whose state blows up: the NaN reaches the batch's finite check
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    # one A1 is one kinematic tree, so one constraint island: finding islands only costs time
    # (a step 14.5 -> 13.4 us, the same trajectory bit for bit; docs/speed.md, "MuJoCo")
    opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    spec.visual.global_.fovy = 60.0  # PyBullet's camera (World.camera_image)
    mu = float(terrain.friction) * PYBULLET_LINK_FRICTION
    solref = [float(mj.solref_timeconst), 1.0]
    robot_geoms = list(spec.geoms)
    for k, g in enumerate(robot_geoms):
        g.name = g.name or f"robot_geom_{k}"  # a pair names its geoms; the URDF's are unnamed
    for name in robot.JOINT_NAMES:
        j = spec.joint(name)
        j.armature = float(armature)
        # MuJoCo's URDF parser turns <limit effort> into a cap on the joint's actuator force
        # (20 N·m at the hips); the actuator model (sim/actuator.py) is the one limit, as in PyBullet
        j.actfrclimited = mujoco.mjtLimited.mjLIMITED_FALSE
    # Two actuators per leg joint, driven through ctrl: a torque motor (ctrl 0..11 = the torque
    # [N·m]) and a damper whose force is -ctrl · ω (ctrl 12..23 = the damping [N·m·s/rad]),
    # a velocity-affine gain that implicitfast integrates implicitly: a motor's back-EMF.
    for name in robot.JOINT_NAMES:
        spec.add_actuator(name=f"{name}_motor", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
    for name in robot.JOINT_NAMES:
        spec.add_actuator(name=f"{name}_back_emf", target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                          gaintype=mujoco.mjtGain.mjGAIN_AFFINE, gainprm=[0.0, 0.0, -1.0] + [0.0] * 7)
    # Contact sensors, returned by every rollout step: each toe's net ground force (found,
    # force in world axes, the force the toe exerts on the ground) and whether the trunk
    # touches the ground. intprm: (data bits found|force, reduce netforce, one slot).
    for toe in robot.TOE_LINK_NAMES:
        spec.add_sensor(name=f"{toe}_ground", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_BODY,
                        objname=toe, reftype=mujoco.mjtObj.mjOBJ_BODY, refname="world", intprm=[3, 3, 1])
    spec.add_sensor(name="trunk_ground", type=mujoco.mjtSensor.mjSENS_CONTACT, objtype=mujoco.mjtObj.mjOBJ_BODY,
                    objname="trunk", reftype=mujoco.mjtObj.mjOBJ_BODY, refname="world", intprm=[1, 0, 1])
    world = spec.worldbody
    plane = world.add_geom(type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 1.0], pos=[0.0, 0.0, terrain.plane_z],
                           name="ground_plane")
    parts = [plane]
    if terrain.uneven:
        h = terrain_mod.surface_heights(terrain, half_extent + terrain.margin)
        n = h.shape[0]
        lo, hi = float(h.min()), float(h.max())
        span = max(hi - lo, 1e-9)
        radius = 0.5 * (n - 1) * terrain.grid
        # rows are y and columns x, as in PyBullet's field (tests/test_terrain.py); MuJoCo
        # stores elevations normalised to [0, 1] times size[2], above the geom's z
        spec.add_hfield(name="ground_field", nrow=n, ncol=n, size=[radius, radius, span, HFIELD_BASE],
                        userdata=((h - lo) / span).ravel(order="C").tolist())
        parts.append(world.add_geom(type=mujoco.mjtGeom.mjGEOM_HFIELD, hfieldname="ground_field",
                                    pos=[0.0, 0.0, lo], name="ground_field"))
    for g in [*robot_geoms, *parts]:
        g.contype, g.conaffinity = 0, 0
    for ground in parts:
        for g in robot_geoms:
            # condim 3: sliding friction mu in both tangent directions, no torsion or rolling
            spec.add_pair(geomname1=ground.name, geomname2=g.name, condim=3, friction=[mu, mu, 0.0, 0.0, 0.0],
                          solref=solref)
    return spec.compile()
