"""PyBullet's joint position limits are soft: a sustained torque pushes a joint past them
(why the retired joint_range probe was run: results/probes/README.md, "Joint position limits")."""

from __future__ import annotations

import pybullet as pb
import pybullet_data
import pytest


def test_pybullet_lets_a_sustained_torque_push_a_hip_past_its_urdf_limit():
    # Isaac Gym holds a1.urdf's limits as hard articulation limits; Bullet's limit constraint gives
    c = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
        r = pb.loadURDF("a1/a1.urdf", [0, 0, 1.0], useFixedBase=True, physicsClientId=c)
        hip = next(j for j in range(pb.getNumJoints(r, physicsClientId=c))
                   if pb.getJointInfo(r, j, physicsClientId=c)[1] == b"FR_hip_joint")
        lower = pb.getJointInfo(r, hip, physicsClientId=c)[8]
        pb.setJointMotorControl2(r, hip, pb.VELOCITY_CONTROL, force=0, physicsClientId=c)
        for _ in range(240):  # 1 s at PyBullet's default 240 Hz, the hip's full 20 N·m outwards
            pb.setJointMotorControl2(r, hip, pb.TORQUE_CONTROL, force=-20.0, physicsClientId=c)
            pb.stepSimulation(physicsClientId=c)
        q = pb.getJointState(r, hip, physicsClientId=c)[0]
    finally:
        pb.disconnect(c)
    assert lower == pytest.approx(-0.803, abs=1e-3)
    assert lower - 0.1 < q < lower - 0.04  # 0.06 rad past it, and held there
