"""Engine-neutral reading of pybullet_data's a1/a1.urdf: the file itself and the trunk's
inertial frame, the frame in which every engine reports the base (PyBullet's convention)."""

from __future__ import annotations

import functools
import xml.etree.ElementTree as ET

import numpy as np

from a1_softmix.robot import urdf_path


def _mat_to_quat(r: np.ndarray) -> np.ndarray:
    """Rotation matrix (3, 3) -> unit quaternion (x, y, z, w) with w >= 0."""
    w = 0.5 * np.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2]))
    x = 0.5 * np.sqrt(max(0.0, 1.0 + r[0, 0] - r[1, 1] - r[2, 2])) * np.sign(r[2, 1] - r[1, 2])
    y = 0.5 * np.sqrt(max(0.0, 1.0 - r[0, 0] + r[1, 1] - r[2, 2])) * np.sign(r[0, 2] - r[2, 0])
    z = 0.5 * np.sqrt(max(0.0, 1.0 - r[0, 0] - r[1, 1] + r[2, 2])) * np.sign(r[1, 0] - r[0, 1])
    q = np.array([x, y, z, w])
    return q / np.linalg.norm(q)


@functools.lru_cache(maxsize=None)
def trunk_inertial_frame() -> tuple[np.ndarray, np.ndarray]:
    """(com (3,) [m], quat (4,) x y z w): the trunk's centre of mass and principal inertia
    axes in the trunk link frame.

    PyBullet reports the base pose in this frame (0.75° off the link frame); the principal
    axes are the eigenvectors of the URDF inertia, ordered and signed as the rotation
    nearest to the link frame, as Bullet's Jacobi diagonalisation leaves them.
    """
    root = ET.parse(urdf_path()).getroot()
    link = next(l for l in root.findall("link") if l.get("name") == "trunk")
    inertial = link.find("inertial")
    com = np.array([float(v) for v in inertial.find("origin").get("xyz").split()])
    i = inertial.find("inertia").attrib
    full = np.array([[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]],
                     [i["ixz"], i["iyz"], i["izz"]]], dtype=float)
    _, vecs = np.linalg.eigh(full)
    # order each eigenvector to the link axis it is closest to, then sign it along that axis
    order = np.argmax(np.abs(vecs), axis=0)
    r = np.zeros((3, 3))
    for col, axis in enumerate(order):
        r[:, axis] = vecs[:, col] * np.sign(vecs[axis, col])
    return com, _mat_to_quat(r)


def link_inertias(joint_pos):
    """Every link's mass, COM and inertia with the legs at joint_pos (12,) [rad]
    (pybullet_engine/links.py: PyBullet reads the URDF and does the kinematics)."""
    from a1_softmix.sim.pybullet_engine.links import link_inertias as read

    return read(joint_pos)
