"""experiments.joint_range, and the soft joint limits that make it worth running."""

from __future__ import annotations

import json

import numpy as np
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


def test_distance_past_a_joint_limit_is_zero_inside_and_the_overshoot_outside():
    from experiments.joint_range import distance_past

    q = np.array([[0.0, -1.0], [0.9, -3.0], [-1.1, -0.5]])
    past = distance_past(q, np.array([-0.8, -2.7]), np.array([0.8, -0.9]))
    np.testing.assert_allclose(past, [[0.0, 0.0], [0.1, 0.3], [0.3, 0.4]], atol=1e-12)


def test_a_standing_robot_keeps_every_joint_inside_the_urdf_limits(tmp_path, standing_policy):
    from experiments import joint_range

    out = joint_range.main(["--checkpoint", str(standing_policy), "--task", "velocity", "--controller", "joint_pd",
                            "--seconds", "1.0", "--out", str(tmp_path / "range.json")])
    assert out["policy_steps"] == 50 and len(out["joints"]) == 12
    assert out["share_of_steps_any_joint_past"] == 0.0
    hip = out["joints"]["FR_hip_joint"]
    assert hip["limits_rad"] == [-0.803, 0.803] and hip["furthest_past_rad"] == 0.0  # a1.urdf's hip limits
    assert json.loads((tmp_path / "range.json").read_text())["setup"]["command"].startswith(
        "python -m experiments.joint_range")
