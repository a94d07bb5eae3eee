"""The MPC's rigid-body model, read from the URDF (never typed by hand)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from a1_softmix import robot
from a1_softmix.sim.urdf import link_inertias


@dataclass(frozen=True)
class BodyModel:
    """Lumped model of the whole robot in its standing pose.

    mass: sum of every link's mass [kg].
    inertia: (3, 3) composite inertia of all links about the whole-robot COM, trunk
        axes [kg m²] (legs in the standing pose; they move, the model does not).
    com: (3,) whole-robot COM relative to the trunk COM, trunk axes [m].
        PyBullet's base position is the trunk COM; the legs pull the true COM down.
    """

    mass: float
    inertia: np.ndarray
    com: np.ndarray
    trunk_com: np.ndarray  # (3,) trunk COM in the trunk frame [m] (PyBullet's base position)


@lru_cache(maxsize=4)
def _read_urdf(joint_pos: tuple[float, ...]) -> tuple[float, tuple, tuple, tuple]:
    base_pos, R_base, trunk_com, links = link_inertias(joint_pos)
    mass = robot.mass()  # the same links' masses, summed once for the whole package
    com = sum(m * p for m, p, _ in links) / mass
    inertia = np.zeros((3, 3))
    for m, p, I in links:  # parallel-axis theorem about the whole COM
        d = p - com
        inertia += I + m * (d @ d * np.eye(3) - np.outer(d, d))
    # World -> trunk axes, relative to the trunk COM.
    com_trunk = R_base.T @ (com - np.array(base_pos))
    inertia_trunk = R_base.T @ inertia @ R_base
    return mass, tuple(map(tuple, inertia_trunk)), tuple(com_trunk), trunk_com


def body_model(joint_pos: np.ndarray = robot.DEFAULT_JOINT_POS) -> BodyModel:
    """Read mass, composite inertia and COM offset from pybullet_data's A1 URDF.

    The links' poses come from the engine behind sim/urdf.py; cached per pose.

    Args:
        joint_pos: (12,) pose of the legs [rad], robot joint order.
    """
    mass, inertia, com, trunk_com = _read_urdf(tuple(float(a) for a in joint_pos))
    return BodyModel(
        mass=mass, inertia=np.array(inertia), com=np.array(com), trunk_com=np.array(trunk_com)
    )
