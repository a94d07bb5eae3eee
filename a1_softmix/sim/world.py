"""The World protocol: what the rest of a1_softmix may ask of a physics engine.

A World holds robots ``global_ids`` of a population of ``num_total`` on one ground. Arrays
are indexed by the robot's position in ``global_ids``, joints in robot joint order
(robot.JOINT_NAMES), velocities in world axes, the base at the trunk's centre of mass in its
principal inertia axes (PyBullet's convention), quaternions x y z w. Each engine lives in its
own subpackage (pybullet_engine, mujoco_engine) and is picked by ``env.sim.engine``; nothing
outside a1_softmix/sim/ imports an engine.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from a1_softmix.sim.state import RobotState

# engine name -> "module:class" of its World; an engine is added here and in its subpackage
ENGINES = {
    "pybullet": "a1_softmix.sim.pybullet_engine.world:PyBulletWorld",
    "mujoco": "a1_softmix.sim.mujoco_engine.world:MujocoWorld",
}


@dataclass
class MujocoConfig:
    """MuJoCo's contact and solver settings (conf/env/default.yaml names the measurement behind
    each)."""

    cone: str = "elliptic"  # elliptic | pyramidal
    impratio: float = 1.0
    solref_timeconst: float = 0.005  # contact time constant [s]
    iterations: int = 100  # Newton solver iterations (it stops early once converged)


@dataclass
class SimConfig:
    engine: str = "pybullet"  # physics engine: pybullet (the paper tables) | mujoco (sim-to-sim, speed)
    dt: float = 0.0025  # physics step [s] (conf/env/default.yaml says why not 5 ms)
    decimation: int = 8  # physics steps per policy step (policy dt 0.02 s)
    spacing: float = 1.5  # distance between spawn points [m]
    robots_per_world: int = 16  # larger PyBullet worlds are slower (conf/env/default.yaml)
    # PyBullet's constraint solver iterations (conf/env/default.yaml says why 20)
    solver_iterations: int = 20
    # The A1's visual meshes change no physics; only rendering (experiments/render.py) loads them.
    visual_shapes: bool = False
    # PyBullet's implicit friction cone lets loaded toes slide (conf/env/default.yaml); False:
    # the pyramid approximation (two friction directions, each limited by μN).
    cone_friction: bool = False
    mujoco: MujocoConfig = field(default_factory=MujocoConfig)


class World(Protocol):
    """One engine's world of robots (see the module docstring for the conventions)."""

    engine: str
    n: int
    # True where the engine steps each robot on its own, so a world's size changes nothing but
    # the calls per step: one world then holds all of a batch's robots (make_worlds)
    steps_robots_alone: bool
    spawn: np.ndarray  # (n, 2) spawn point of each robot [m]

    def reset_robots(self, idx, base_pos, base_quat, q, base_lin_vel=None, base_ang_vel=None) -> None:
        """Place robots idx (k,) at base_pos (k,3) [m], base_quat (k,4), joints q (k,12) [rad]."""

    def apply_torques(self, tau: np.ndarray, damping: np.ndarray | None = None) -> None:
        """Joint torques (n, 12) [N·m] for the next step, and joint damping (n, 12)
        [N·m·s/rad] to integrate over it (None: none)."""

    def step(self) -> None:
        """Advance every robot by one physics step."""

    def damping_speeds(self, dq: np.ndarray) -> np.ndarray:
        """(n, 12) [rad/s] the joint speeds the last step's damping acted at, given the speeds
        dq (n, 12) the step ended with: dq itself where the engine integrates the damping
        implicitly, the speed it predicted for the step's end where it applies it explicitly."""

    def read_joints(self, q: np.ndarray, dq: np.ndarray) -> None:
        """Fill q, dq (n, 12) in place [rad, rad/s]."""

    def read_unclamped_speed(self, out: np.ndarray) -> None:
        """Fill out (n,) with each robot's fastest |joint speed| [rad/s] of the last step as the
        engine integrated it, before its joint speed clamp."""

    def read_base(self, state: RobotState, sl: slice) -> None:
        """Fill base_pos, base_quat, base_lin_vel, base_ang_vel of state[sl]."""

    def read_contacts(self, foot_force: np.ndarray, trunk_contact: np.ndarray) -> None:
        """Fill foot_force (n, 4, 3) [N, world axes, on the robot] and trunk_contact (n,)."""

    def read_sanity(self, rows: np.ndarray) -> None:
        """Fill the columns of sanity.FIELDS the world knows, rows (n, F)."""

    def mass_matrix(self, i: int = 0, full: bool = False) -> np.ndarray:
        """(12, 12) joint-space mass matrix of robot i [kg·m²], rotor inertia included; full:
        (18, 18) with the engine's 6 base coordinates first."""

    def camera_image(self, i: int, yaw: float, width: int, height: int, distance: float = 1.2,
                     pitch: float = -20.0) -> np.ndarray:
        """(height, width, 3) uint8 picture of robot i from a camera aimed at its trunk, yaw and
        pitch [deg] about it at ``distance`` [m] (rendering only; the visual meshes need
        ``env.sim.visual_shapes``)."""

    def close(self) -> None:
        """Free the engine's resources."""


def spawn_xy(global_ids: np.ndarray, num_total: int, spacing: float) -> np.ndarray:
    """Spawn point (k, 2) [m] of each robot, on a square grid centred at the origin.

    Depends only on the robot's global index, so a robot is in the same place
    whichever worker or world holds it.
    """
    cols = int(np.ceil(np.sqrt(num_total)))
    ids = np.asarray(global_ids)
    grid = np.stack([ids // cols, ids % cols], axis=-1).astype(float)
    return (grid - 0.5 * (cols - 1)) * spacing


def spacing_extent(num_total: int, spacing: float) -> float:
    """Side [m] of the square the spawn grid of ``num_total`` robots covers."""
    return (int(np.ceil(np.sqrt(num_total))) - 1) * spacing


def check_engine(sim: SimConfig) -> None:
    """Raise ConfigError naming env.sim.engine and the allowed values."""
    from a1_softmix.errors import ConfigError

    if sim.engine not in ENGINES:
        raise ConfigError(f"env.sim.engine={sim.engine}: allowed values are {', '.join(ENGINES)}")
    mj = sim.mujoco
    if mj.cone not in ("elliptic", "pyramidal"):
        raise ConfigError(f"env.sim.mujoco.cone={mj.cone}: allowed values are elliptic, pyramidal")
    if not (mj.impratio >= 1.0 and mj.solref_timeconst > 0 and int(mj.iterations) >= 1):
        raise ConfigError("env.sim.mujoco: impratio must be >= 1, solref_timeconst > 0 [s], iterations >= 1")


def engine_class(engine: str) -> type:
    """The World class of ``engine`` (a key of ENGINES), imported on first use."""
    module, name = ENGINES[engine].split(":")
    return getattr(importlib.import_module(module), name)


def robots_per_world(sim: SimConfig, n: int) -> int:
    """How many of a batch's n robots one world holds: ``sim.robots_per_world`` where robots
    share the engine's solver (PyBullet: one client, slower per robot as it fills), all n where
    each robot steps alone (MuJoCo: fewer, larger calls)."""
    check_engine(sim)
    return max(1, n if engine_class(sim.engine).steps_robots_alone else sim.robots_per_world)


def make_world(global_ids, num_total: int, sim: SimConfig, terrain, actuator) -> World:
    """The World of ``sim.engine`` for robots ``global_ids``; ``actuator`` (sim/actuator.py)
    tells the engine its rotor inertia and joint speed clamp."""
    check_engine(sim)
    ids = np.asarray(global_ids)
    spawn = spawn_xy(ids, num_total, sim.spacing)
    half = 0.5 * spacing_extent(num_total, sim.spacing)
    return engine_class(sim.engine)(ids, num_total, sim, terrain, actuator, spawn, half)
