"""Ground for one PyBullet world: the paper's flat plane or uneven heightfield.

Every static ground part is put in collision group 1 with mask 2 and robots in group 2
with mask 1, so ground parts never collide with each other (a heightfield that may
touch the plane was measured 30x slower, shared/FACTS.md) and robots never collide
with each other (the paper disables robot-robot collisions).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from a1_softmix.sim.bullet import pb, pybullet_data

GROUND_GROUP, GROUND_MASK = 1, 2
ROBOT_GROUP, ROBOT_MASK = 2, 1


@dataclass
class TerrainConfig:
    name: str = "flat"
    friction: float = 10.0  # lateral friction of the ground (paper: 10.0)
    restitution: float = 0.0
    uneven: bool = False
    height_range: float = 0.05  # heights ~ U(-h, h) [m]
    grid: float = 0.2  # heightfield cell size [m]
    margin: float = 35.0  # heightfield extends this far beyond the spawn grid [m]
    seed: int = 0  # terrain seed (fixed: the same ground for training and evaluation)
    # Heightfield values below the z = 0 plane are raised to 0. The paper's surface is
    # max(mesh, plane); built literally, toes slip between the plane and the mesh's
    # underside and are held down by it (seen with the MPC: 6 of 64 robots caught).
    # Clipping keeps the same surface at every grid point and leaves no gap.
    clip_to_plane: bool = True
    # Height of the plane [m]. Flat ground: 0, the ground itself. Uneven ground: at or below
    # the field's lowest point (0 when clipped), where it catches what tunnels through the
    # field; at 0 it touches every link on a clipped cell a second time.
    plane_z: float = 0.0


def heightfield_heights(cfg: TerrainConfig, half_extent: float) -> np.ndarray:
    """Seeded heights (rows, cols) [m] on a square grid centred at the world origin.

    The grid is a function of (seed, cell size, extent) only, so every world built
    with the same config sees the same ground at the same (x, y).
    """
    n = 2 * int(np.ceil(half_extent / cfg.grid)) + 1
    rng = np.random.default_rng(cfg.seed)
    return rng.uniform(-cfg.height_range, cfg.height_range, size=(n, n))


def surface_heights(cfg: TerrainConfig, half_extent: float) -> np.ndarray:
    """The heightfield as built: ``heightfield_heights``, raised to the plane if clipped."""
    h = heightfield_heights(cfg, half_extent)
    return np.maximum(h, 0.0) if cfg.clip_to_plane else h


def check(cfg: TerrainConfig) -> None:
    """Raise ConfigError naming the key when the ground config is not allowed."""
    from a1_softmix.errors import ConfigError

    if cfg.grid <= 0 or cfg.height_range < 0:
        raise ConfigError("terrain.grid must be > 0 and terrain.height_range >= 0")
    if not cfg.friction > 0 or not cfg.restitution >= 0:
        raise ConfigError(f"terrain.friction={cfg.friction}, terrain.restitution={cfg.restitution}: "
                          "friction must be > 0, restitution >= 0")
    lowest = (0.0 if cfg.clip_to_plane else -cfg.height_range) if cfg.uneven else 0.0
    if cfg.uneven and cfg.plane_z > lowest:
        raise ConfigError(f"terrain.plane_z={cfg.plane_z}: must be <= {lowest} (the field's lowest point)")
    if not cfg.uneven and cfg.plane_z != 0.0:
        raise ConfigError(f"terrain.plane_z={cfg.plane_z}: flat ground is the plane at 0; allowed: 0.0")


def _ground_part(client: int, body: int, cfg: TerrainConfig) -> None:
    pb.changeDynamics(
        body, -1, lateralFriction=cfg.friction, restitution=cfg.restitution, physicsClientId=client
    )
    pb.setCollisionFilterGroupMask(body, -1, GROUND_GROUP, GROUND_MASK, physicsClientId=client)


def build_ground(client: int, cfg: TerrainConfig, half_extent: float) -> list[int]:
    """Create the ground in ``client``; returns the body ids of its parts.

    Args:
        half_extent: half the side of the square the robots spawn in [m]; the
            heightfield covers it plus ``cfg.margin`` on every side.
    """
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=client)
    plane = pb.loadURDF("plane.urdf", [0.0, 0.0, cfg.plane_z], physicsClientId=client)
    _ground_part(client, plane, cfg)
    bodies = [plane]
    if cfg.uneven:
        h = surface_heights(cfg, half_extent + cfg.margin)
        rows, cols = h.shape
        shape = pb.createCollisionShape(
            pb.GEOM_HEIGHTFIELD,
            meshScale=[cfg.grid, cfg.grid, 1.0],
            heightfieldData=h.ravel(order="C").tolist(),
            numHeightfieldRows=rows,
            numHeightfieldColumns=cols,
            physicsClientId=client,
        )
        # Bullet centres a heightfield between its min and max height: shift it back
        # so that heights are absolute.
        z = 0.5 * (h.max() + h.min())
        field = pb.createMultiBody(0, shape, basePosition=[0, 0, z], physicsClientId=client)
        _ground_part(client, field, cfg)
        bodies.append(field)
    return bodies
