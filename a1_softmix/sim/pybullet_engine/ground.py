"""Ground for one PyBullet world: the paper's flat plane or uneven heightfield
(sim/terrain.py holds the engine-neutral config and heights).

Every static ground part is put in collision group 1 with mask 2 and robots in group 2
with mask 1, so ground parts never collide with each other (a heightfield that may
touch the plane was measured 30x slower, shared/FACTS.md) and robots never collide
with each other (the paper disables robot-robot collisions).
"""

from __future__ import annotations

from a1_softmix.sim import terrain as terrain_mod
from a1_softmix.sim.pybullet_engine.bullet import pb, pybullet_data

GROUND_GROUP, GROUND_MASK = 1, 2
ROBOT_GROUP, ROBOT_MASK = 2, 1


def _ground_part(client: int, body: int, cfg: terrain_mod.TerrainConfig) -> None:
    pb.changeDynamics(
        body, -1, lateralFriction=cfg.friction, restitution=cfg.restitution, physicsClientId=client
    )
    pb.setCollisionFilterGroupMask(body, -1, GROUND_GROUP, GROUND_MASK, physicsClientId=client)


def build_ground(client: int, cfg: terrain_mod.TerrainConfig, half_extent: float) -> list[int]:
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
        h = terrain_mod.surface_heights(cfg, half_extent + cfg.margin)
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
