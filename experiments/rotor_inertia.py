"""Motor rotor inertia (armature) in PyBullet: do geared rotor links model it, and at what cost?

    python -m experiments.rotor_inertia [--armature 0.01]

The A1's URDF has no rotor inertia; Unitree's own MuJoCo model of the A1
(unitreerobotics/unitree_mujoco, data/a1/xml/a1.xml) gives every joint armature 0.01 kg·m²
(and frictionloss 0.2 N·m), as does MuJoCo Menagerie's. ``a1_softmix/sim/rotors.py`` models it
(``actuator.armature``); to evaluate a policy on rotors, add ``actuator.armature=0.01`` to
``a1_softmix.evaluate``.

Prints, for one leg of a fixed-base robot without gravity:
- the effective inertia each joint shows when driven alone (torque / acceleration over
  the first 4 steps), with and without rotors, against the oracle from PyBullet's own
  mass matrix: 1 / (M⁻¹)_jj, and 1 / ((M + armature·I)⁻¹)_jj;
- the physics rate of 16 robots standing under random PD targets, both models side by side.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from a1_softmix import robot
from a1_softmix.sim import rotors
from a1_softmix.sim.bullet import pb, pybullet_data

DT = 0.0025
LEG = ("FR_hip_joint", "FR_upper_joint", "FR_lower_joint")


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


def substeps_per_s(urdf: str, gear: float | None, n: int = 16, steps: int = 800) -> float:
    """Robot-substeps per second of n robots on a plane under random PD targets."""
    c = pb.connect(pb.DIRECT)
    rng = np.random.default_rng(0)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        pb.setPhysicsEngineParameter(fixedTimeStep=DT, numSolverIterations=20, solverResidualThreshold=0.0,
                                     enableConeFriction=0, physicsClientId=c)
        pb.setGravity(0, 0, -robot.GRAVITY, physicsClientId=c)
        pb.loadURDF("plane.urdf", physicsClientId=c)
        bots = []
        for i in range(n):
            b, names = load(c, urdf, [1.5 * (i % 4), 1.5 * (i // 4), robot.STANDING_HEIGHT], False, gear)
            bots.append((b, [names[j] for j in robot.JOINT_NAMES]))
        t0 = time.perf_counter()
        for _ in range(steps):
            for b, ids in bots:
                st = pb.getJointStates(b, ids, physicsClientId=c)
                q, dq = np.array([s[0] for s in st]), np.array([s[1] for s in st])
                target = robot.DEFAULT_JOINT_POS + 0.3 * rng.uniform(-1, 1, 12)
                tau = np.clip(40.0 * (target - q) - 1.0 * dq, -33.5, 33.5)
                pb.setJointMotorControlArray(b, ids, pb.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        return n * steps / (time.perf_counter() - t0)
    finally:
        pb.disconnect(c)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--armature", type=float, default=0.01, help="reflected rotor inertia [kg·m²]")
    a = ap.parse_args()
    plain, gear = os.path.join(pybullet_data.getDataPath(), robot.URDF), rotors.GEAR
    geared = rotors.rotor_urdf(a.armature)
    for joint in LEG:
        o_plain, o_arm = oracle_inertia(joint, a.armature)
        print(f"{joint}: effective inertia [kg·m²] plain {effective_inertia(plain, None, joint):.4f} "
              f"(oracle {o_plain:.4f}), with rotors {effective_inertia(geared, gear, joint):.4f} "
              f"(oracle {o_arm:.4f})")
    rates = {k: [] for k in ("plain", "rotors")}
    for _ in range(2):  # interleaved, so a busy machine slows both alike
        rates["plain"].append(substeps_per_s(plain, None))
        rates["rotors"].append(substeps_per_s(geared, gear))
    p, r = np.mean(rates["plain"]), np.mean(rates["rotors"])
    print(f"physics: plain {p:.0f}, with rotors {r:.0f} robot-substeps/s: rotors cost {p / r:.2f}x")


if __name__ == "__main__":
    main()
