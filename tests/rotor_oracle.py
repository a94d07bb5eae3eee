"""The oracle of tests/test_actuator.py's rotor test: a joint's effective inertia [kg·m²] from
PyBullet's own mass matrix, 1/(M⁻¹)_jj (and 1/((M + armature I)⁻¹)_jj), against the inertia a
driven joint shows (torque / acceleration) with and without geared rotor links.

Kept from the retired probe experiments/rotor_inertia.py (its answer: results/probes/README.md,
"Retired probes"). A test's oracle reads PyBullet directly on purpose: it checks the model that
a1_softmix/sim/pybullet_engine/rotors.py builds against the engine's own numbers.
"""

from __future__ import annotations

import os

import numpy as np

from a1_softmix import robot
from a1_softmix.sim.pybullet_engine import rotors
from a1_softmix.sim.pybullet_engine.bullet import pb, pybullet_data

DT = 0.0025  # [s], the env's physics step
def load(client: int, urdf: str, pos, fixed: bool, gear: float | None) -> tuple[int, dict]:
    """One robot at its standing pose, motors off; rotors geared to their joints if gear
    (``urdf`` then from ``rotors.rotor_urdf``)."""
    b = pb.loadURDF(urdf, pos, useFixedBase=fixed, flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=client)
    names = {pb.getJointInfo(b, j, physicsClientId=client)[1].decode(): j
             for j in range(pb.getNumJoints(b, physicsClientId=client))}
    for j in range(pb.getNumJoints(b, physicsClientId=client)):
        pb.setJointMotorControl2(b, j, pb.VELOCITY_CONTROL, force=0, physicsClientId=client)
    for name, q in zip(robot.JOINT_NAMES, robot.DEFAULT_JOINT_POS):
        pb.resetJointState(b, names[name], float(q), physicsClientId=client)
    if gear:
        rotors.gear_rotors(client, b, gear)
    return b, names


def effective_inertia(urdf: str, gear: float | None, joint: str, torque: float = 10.0, steps: int = 4) -> float:
    c = pb.connect(pb.DIRECT)
    try:
        pb.setPhysicsEngineParameter(fixedTimeStep=DT, physicsClientId=c)
        pb.setGravity(0, 0, 0, physicsClientId=c)
        b, names = load(c, urdf, [0, 0, 1], True, gear)
        for _ in range(steps):
            pb.setJointMotorControl2(b, names[joint], pb.TORQUE_CONTROL, force=torque, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        return torque / (pb.getJointState(b, names[joint], physicsClientId=c)[1] / (steps * DT))
    finally:
        pb.disconnect(c)


def oracle_inertia(joint: str, armature: float) -> tuple[float, float]:
    """1/(M⁻¹)_jj without and with armature on every joint, from PyBullet's mass matrix."""
    c = pb.connect(pb.DIRECT)
    try:
        b, names = load(c, os.path.join(pybullet_data.getDataPath(), robot.URDF), [0, 0, 1], True, None)
        moving = [j for j in range(pb.getNumJoints(b, physicsClientId=c))
                  if pb.getJointInfo(b, j, physicsClientId=c)[2] == pb.JOINT_REVOLUTE]
        q = [pb.getJointState(b, j, physicsClientId=c)[0] for j in moving]
        m = np.array(pb.calculateMassMatrix(b, q, physicsClientId=c))
        k = moving.index(names[joint])
        return 1.0 / np.linalg.inv(m)[k, k], 1.0 / np.linalg.inv(m + armature * np.eye(len(m)))[k, k]
    finally:
        pb.disconnect(c)
