"""Motor rotor inertia (armature) as geared rotor links: PyBullet has no armature parameter.

A joint motor's rotor spins ``GEAR`` times as fast as its joint, so it adds its inertia
times GEAR² (the armature) to the joint's effective inertia, and almost nothing to the
robot's as a whole. Modelled here as it is built: one rotor link per leg joint, on the
joint's parent link and about the joint's axis, with inertia armature / GEAR², tied to the
joint by a gear constraint. ``tests/test_actuator.py`` checks the effective inertia each
joint then shows against PyBullet's own mass matrix plus the armature.

Cost: 12 more links and 12 constraints per robot, about 2.5 times the physics time
(measured: results/probes/README.md).
"""

from __future__ import annotations

import functools
import os
import tempfile
import xml.etree.ElementTree as ET

from a1_softmix import robot
from a1_softmix.sim.pybullet_engine.bullet import pb, pybullet_data

GEAR = 9.0  # rotor turns per joint turn (the reflected inertia does not depend on it)
ROTOR_MASS = 0.001  # [kg], as the URDF's own massless helper links


def rotor_name(joint: str) -> str:
    return f"{joint}_rotor"


@functools.lru_cache(maxsize=None)
def rotor_urdf(armature: float, gear: float = GEAR) -> str:
    """Path of a1.urdf with a rotor link per leg joint, written once per process and value."""
    src = os.path.join(pybullet_data.getDataPath(), robot.URDF)
    tree = ET.parse(src)
    root = tree.getroot()
    for mesh in root.iter("mesh"):  # the meshes stay where they are
        mesh.set("filename", os.path.join(os.path.dirname(src), mesh.get("filename")))
    inertia = repr(armature / gear**2)
    joints = {j.get("name"): j for j in root.findall("joint")}
    for name in robot.JOINT_NAMES:
        j = joints[name]
        origin = j.find("origin")
        link = ET.SubElement(root, "link", name=rotor_name(name))
        inertial = ET.SubElement(link, "inertial")
        ET.SubElement(inertial, "origin", rpy="0 0 0", xyz="0 0 0")
        ET.SubElement(inertial, "mass", value=repr(ROTOR_MASS))
        ET.SubElement(inertial, "inertia", ixx=inertia, iyy=inertia, izz=inertia, ixy="0", ixz="0", iyz="0")
        rj = ET.SubElement(root, "joint", name=f"{rotor_name(name)}_joint", type="continuous")
        ET.SubElement(rj, "origin", rpy=origin.get("rpy", "0 0 0"), xyz=origin.get("xyz", "0 0 0"))
        ET.SubElement(rj, "parent", link=j.find("parent").get("link"))
        ET.SubElement(rj, "child", link=rotor_name(name))
        ET.SubElement(rj, "axis", xyz=j.find("axis").get("xyz"))
    path = os.path.join(tempfile.mkdtemp(prefix="a1_softmix_rotors_"), "a1_rotors.urdf")
    tree.write(path)
    return path


def gear_rotors(client: int, body: int, gear: float = GEAR) -> None:
    """Tie each rotor of ``body`` to its joint and switch the rotors' default motors off."""
    names = {pb.getJointInfo(body, j, physicsClientId=client)[1].decode(): j
             for j in range(pb.getNumJoints(body, physicsClientId=client))}
    for name in robot.JOINT_NAMES:
        rotor = names[f"{rotor_name(name)}_joint"]
        pb.setJointMotorControl2(body, rotor, pb.VELOCITY_CONTROL, force=0.0, physicsClientId=client)
        c = pb.createConstraint(body, names[name], body, rotor, pb.JOINT_GEAR, [0, 1, 0], [0, 0, 0], [0, 0, 0],
                                physicsClientId=client)
        # gearRatio -1/gear: the rotor turns gear times as fast, the same way; erp 0 makes it
        # a pure velocity constraint (the rotor's angle is of no interest)
        pb.changeConstraint(c, gearRatio=-1.0 / gear, maxForce=1e4, erp=0.0, physicsClientId=client)
