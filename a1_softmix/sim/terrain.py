"""The paper's grounds, engine-neutral: the flat plane or the uneven heightfield's config and
heights. Each engine builds them (pybullet_engine/ground.py, mujoco_engine/model.py)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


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
