"""The A1's links at a pose, read through PyBullet's own URDF loader and kinematics: what the
MPC's body model (control/mpc/model.py) sums into one rigid body."""

from __future__ import annotations

import numpy as np

from a1_softmix import robot
from a1_softmix.rotations import quat_to_matrix
from a1_softmix.sim.pybullet_engine.bullet import pb, pybullet_data


def link_inertias(joint_pos):
    """(base_pos (3,), R_base (3, 3), trunk_com (3,), [(mass, COM (3,), inertia (3, 3))]) of
    every link, trunk first, world frame, the trunk 1 m up and the legs at joint_pos (12,)."""
    cid = pb.connect(pb.DIRECT)
    try:
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
        body = pb.loadURDF(robot.URDF, [0, 0, 1], physicsClientId=cid)
        names = {
            pb.getJointInfo(body, j, physicsClientId=cid)[1].decode(): j
            for j in range(pb.getNumJoints(body, physicsClientId=cid))
        }
        for name, angle in zip(robot.JOINT_NAMES, joint_pos):
            pb.resetJointState(body, names[name], angle, physicsClientId=cid)
        base_pos, base_orn = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
        R_base = quat_to_matrix(base_orn)
        links = []  # (mass, COM world, inertia world) of every link, base first
        for link in range(-1, pb.getNumJoints(body, physicsClientId=cid)):
            info = pb.getDynamicsInfo(body, link, physicsClientId=cid)
            mass, diag = info[0], np.array(info[2])
            if link == -1:
                trunk_com = tuple(info[3])
                pos = np.array(base_pos)
                R = R_base @ quat_to_matrix(info[4])  # principal axes of the trunk
            else:
                ls = pb.getLinkState(body, link, computeForwardKinematics=True, physicsClientId=cid)
                pos, R = np.array(ls[0]), quat_to_matrix(ls[1])  # COM frame
            links.append((mass, pos, R @ np.diag(diag) @ R.T))
    finally:
        pb.disconnect(cid)
    return np.array(base_pos), R_base, trunk_com, links
