"""Unitree A1 constants, as pybullet_data's ``a1/a1.urdf`` defines them.

Joint order everywhere in a1_softmix: legs FR, FL, RR, RL, each (hip, thigh, calf),
so index ``3 * leg + j``. Angles in rad, torques in N·m, lengths in m.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from functools import lru_cache

import numpy as np

URDF = "a1/a1.urdf"  # relative to pybullet_data.getDataPath()

LEGS = ("FR", "FL", "RR", "RL")
NUM_LEGS = len(LEGS)
JOINTS_PER_LEG = 3
NUM_JOINTS = NUM_LEGS * JOINTS_PER_LEG

# URDF joint names in our joint order; the sim looks their ids up by name.
JOINT_NAMES = tuple(
    f"{leg}_{part}_joint" for leg in LEGS for part in ("hip", "upper", "lower")
)
TOE_LINK_NAMES = tuple(f"{leg}_toe" for leg in LEGS)

# +1 for left legs, -1 for right legs (the hip offset l0 points outwards).
LEG_SIDE = np.array([-1.0, 1.0, -1.0, 1.0])
# Hip joint positions in the trunk frame (x forward, y left, z up) [m].
HIP_OFFSETS = np.array(
    [[0.183, -0.047, 0.0], [0.183, 0.047, 0.0], [-0.183, -0.047, 0.0], [-0.183, 0.047, 0.0]]
)
L0 = 0.08505  # hip -> thigh joint, sideways [m]
L1 = 0.2  # thigh length [m]
L2 = 0.2  # calf length [m]
TOE_RADIUS = 0.02  # toe collision sphere [m]

_PER_LEG_LOWER = np.array([-0.802851455917, -1.0471975512, -2.69653369433])
_PER_LEG_UPPER = np.array([0.802851455917, 4.18879020479, -0.916297857297])
JOINT_LOWER = np.tile(_PER_LEG_LOWER, NUM_LEGS)  # (12,) [rad]
JOINT_UPPER = np.tile(_PER_LEG_UPPER, NUM_LEGS)  # (12,) [rad]
TORQUE_LIMITS = np.tile([20.0, 55.0, 55.0], NUM_LEGS)  # (12,) [N·m]

# Standing pose: toes straight below the thigh joints, trunk about 0.27 m high.
DEFAULT_JOINT_POS = np.tile([0.0, 0.9, -1.8], NUM_LEGS)  # (12,) [rad]
# Trunk COM height at which the standing pose puts the toe spheres on z = 0.
STANDING_HEIGHT = 0.2486 + TOE_RADIUS + 0.0005

GRAVITY = 9.81  # [m/s^2]


def urdf_path() -> str:
    """Absolute path of ``URDF`` in pybullet_data (the data package only; no engine is imported)."""
    import pybullet_data

    return os.path.join(pybullet_data.getDataPath(), URDF)


@lru_cache(maxsize=1)
def mass() -> float:
    """Total mass of the robot [kg]: every link's ``<inertial><mass>`` in the URDF, summed.

    The one source of the robot's weight (mass × GRAVITY [N]) for the observations and the MPC.
    """
    links = ET.parse(urdf_path()).getroot().iterfind("link/inertial/mass")
    return math.fsum(float(m.get("value")) for m in links)
