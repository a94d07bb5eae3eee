"""Ground and world: heightfield placement, ground material, robot-robot collisions.

Heightfield mapping, found by ray casting: heights[row, col] lies at
x = (col - (n-1)/2) · grid, y = (row - (n-1)/2) · grid (rows run along y, columns
along x; the centre vertex at the world origin), at the height the array gives.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pytest

from a1_softmix import robot
from a1_softmix.sim import terrain
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.pybullet_engine import ground
from a1_softmix.sim.world import SimConfig, World, make_world

NUDGE = 1e-7  # rays exactly on the far boundary vertices miss; move them inside


@pytest.fixture
def client():
    c = pb.connect(pb.DIRECT)
    yield c
    pb.disconnect(c)


def _ray_heights(c: int, x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """First hit straight down from z = 1 m at each (x, y); NaN where nothing is hit."""
    x = x - np.sign(x) * NUDGE
    y = y - np.sign(y) * NUDGE
    starts = [(a, b, 1.0) for a, b in zip(x.ravel(), y.ravel())]
    ends = [(a, b, -1.0) for a, b in zip(x.ravel(), y.ravel())]
    hits = pb.rayTestBatch(starts, ends, physicsClientId=c)
    return np.array([h[3][2] if h[0] >= 0 else np.nan for h in hits]).reshape(x.shape)


def _make_ray_visible(c: int, bodies: list[int]) -> None:
    # Ground parts have collision mask 2 (robots only), which rays (group 1) do not
    # match; widen the mask so rays see them. Geometry is untouched.
    for b in bodies:
        pb.setCollisionFilterGroupMask(b, -1, ground.GROUND_GROUP, -1, physicsClientId=c)


def _grid_xy(n: int, grid: float) -> tuple[np.ndarray, np.ndarray]:
    rows, cols = np.meshgrid(np.arange(n), np.arange(n), indexing="ij")
    half = 0.5 * (n - 1)
    return (cols - half) * grid, (rows - half) * grid


def test_heightfield_heights_match_pybullet_at_grid_points(client):
    cfg = TerrainConfig(uneven=True, margin=1.0, clip_to_plane=False)
    bodies = ground.build_ground(client, cfg, half_extent=1.0)
    h = terrain.heightfield_heights(cfg, 1.0 + cfg.margin)
    n = h.shape[0]
    assert h.shape == (21, 21)  # 2 ceil(2.0 / 0.2) + 1
    pb.removeBody(bodies[0], physicsClientId=client)  # the plane would hide heights < 0
    _make_ray_visible(client, bodies[1:])
    x, y = _grid_xy(n, cfg.grid)
    z = _ray_heights(client, x, y)
    assert not np.isnan(z).any()
    np.testing.assert_allclose(z, h, atol=1e-6)
    # and not the transposed or mirrored array (they differ by centimetres)
    for other in (h.T, h[::-1], h[:, ::-1]):
        assert np.abs(z - other).max() > 0.02


def test_heights_are_uniform_in_the_papers_range():
    h = terrain.heightfield_heights(TerrainConfig(uneven=True), 10.0)
    assert h.min() >= -0.05 and h.max() <= 0.05
    assert h.min() < -0.049 and h.max() > 0.049
    assert abs(h.mean()) < 0.002


def test_heightfield_is_the_same_for_the_same_seed_and_differs_for_another():
    a = terrain.heightfield_heights(TerrainConfig(uneven=True, seed=3), 2.0)
    b = terrain.heightfield_heights(TerrainConfig(uneven=True, seed=3), 2.0)
    c = terrain.heightfield_heights(TerrainConfig(uneven=True, seed=4), 2.0)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 0.01


def test_uneven_ground_with_plane_is_the_upper_of_heightfield_and_z0(client):
    cfg = TerrainConfig(uneven=True, margin=1.0)
    bodies = ground.build_ground(client, cfg, half_extent=1.0)
    assert len(bodies) == 2
    _make_ray_visible(client, bodies)
    h = terrain.heightfield_heights(cfg, 2.0)
    x, y = _grid_xy(h.shape[0], cfg.grid)
    np.testing.assert_allclose(_ray_heights(client, x, y), np.maximum(h, 0.0), atol=1e-6)


def test_default_margin_heightfield_mapping_holds_on_a_large_grid(client):
    """The training-size field (margin 35 m): spot-check 2000 random grid points."""
    cfg = TerrainConfig(uneven=True, clip_to_plane=False)
    bodies = ground.build_ground(client, cfg, half_extent=2.25)
    h = terrain.heightfield_heights(cfg, 2.25 + cfg.margin)
    pb.removeBody(bodies[0], physicsClientId=client)
    _make_ray_visible(client, bodies[1:])
    x, y = _grid_xy(h.shape[0], cfg.grid)
    pick = np.random.default_rng(0).choice(h.size, 2000, replace=False)
    z = _ray_heights(client, x.ravel()[pick], y.ravel()[pick])
    np.testing.assert_allclose(z, h.ravel()[pick], atol=1e-6)


@pytest.mark.parametrize("uneven", [False, True])
def test_ground_friction_is_ten_and_restitution_zero(client, uneven):
    bodies = ground.build_ground(client, TerrainConfig(uneven=uneven, margin=1.0), half_extent=1.0)
    assert len(bodies) == (2 if uneven else 1)
    for b in bodies:
        info = pb.getDynamicsInfo(b, -1, physicsClientId=client)
        assert info[1] == pytest.approx(10.0)  # lateral friction
        assert info[5] == 0.0  # restitution
        assert info[0] == 0.0  # static (mass 0)
        assert pb.getBasePositionAndOrientation(b, physicsClientId=client)[0][:2] == (0.0, 0.0)


def test_flat_ground_top_is_at_z0(client):
    bodies = ground.build_ground(client, TerrainConfig(), half_extent=1.0)
    _make_ray_visible(client, bodies)
    x, y = np.array([0.0, 3.0, -7.5]), np.array([0.0, -2.0, 11.0])
    np.testing.assert_allclose(_ray_heights(client, x, y), 0.0, atol=1e-9)


# --- robots in one world ------------------------------------------------------------------
def _stand(world: World, steps: int) -> None:
    n = world.n
    q, dq = np.zeros((n, 12)), np.zeros((n, 12))
    for _ in range(steps):
        world.read_joints(q, dq)
        tau = np.clip(55.0 * (robot.DEFAULT_JOINT_POS - q) - 2.0 * dq, -robot.TORQUE_LIMITS, robot.TORQUE_LIMITS)
        world.apply_torques(tau)
        world.step()


def test_two_robots_at_the_same_spot_do_not_collide_but_stand_on_the_ground():
    w = make_world(np.array([0, 1]), 2, SimConfig(spacing=0.0), TerrainConfig(), Actuator(ActuatorConfig(name="ideal", effort_limit=[20.0, 55.0, 55.0], velocity_limit=[100.0, 100.0, 100.0], saturation_effort=None)))
    try:
        np.testing.assert_array_equal(w.spawn[0], w.spawn[1])
        pos = np.tile([0.0, 0.0, robot.STANDING_HEIGHT], (2, 1))
        quat = np.tile([0.0, 0.0, 0.0, 1.0], (2, 1))
        w.reset_robots([0, 1], pos, quat, np.tile(robot.DEFAULT_JOINT_POS, (2, 1)))
        _stand(w, 200)  # 1 s
        c, (a, b), plane = w.client, w.bodies, w.ground[0]
        assert pb.getContactPoints(bodyA=a, bodyB=b, physicsClientId=c) == ()
        assert pb.getClosestPoints(a, b, 0.0, physicsClientId=c) != ()  # they do overlap
        for body in (a, b):
            p, _ = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            np.testing.assert_allclose(p[:2], [0.0, 0.0], atol=0.02)  # nobody was pushed away
            assert abs(p[2] - robot.STANDING_HEIGHT) < 0.03
            links = {cp[3] for cp in pb.getContactPoints(bodyA=body, bodyB=plane, physicsClientId=c)}
            assert links == set(w.toe_ids)  # all four toes, and only toes, touch the ground
        fz = np.zeros((2, 4, 3))
        trunk = np.zeros(2, dtype=bool)
        w.read_contacts(fz, trunk)
        assert not trunk.any()
        # the ground carries each robot's weight, 12.458 kg × 9.81 = 122.2 N
        np.testing.assert_allclose(fz[:, :, 2].sum(axis=1), 122.2, rtol=0.05)
    finally:
        w.close()


def test_clipped_heightfield_never_dips_below_the_plane(client):
    cfg = TerrainConfig(uneven=True, margin=1.0)
    bodies = ground.build_ground(client, cfg, half_extent=1.0)
    raw = terrain.heightfield_heights(cfg, 1.0 + cfg.margin)
    pb.removeBody(bodies[0], physicsClientId=client)  # look at the heightfield alone
    _make_ray_visible(client, bodies[1:])
    x, y = _grid_xy(raw.shape[0], cfg.grid)
    z = _ray_heights(client, x, y)
    assert (raw < 0).mean() > 0.4  # half the paper's heights lie below z = 0 ...
    np.testing.assert_allclose(z, np.maximum(raw, 0.0), atol=1e-6)  # ... and are raised to it


@pytest.mark.parametrize("uneven, plane_z, ok", [
    (True, 0.0, True), (True, -0.03, True), (True, 0.01, False), (False, 0.0, True), (False, -0.03, False),
])
def test_plane_height_must_lie_at_or_below_the_fields_lowest_point(uneven, plane_z, ok):
    from a1_softmix.errors import ConfigError

    cfg = TerrainConfig(uneven=uneven, plane_z=plane_z)
    if ok:
        terrain.check(cfg)
    else:
        with pytest.raises(ConfigError, match="terrain.plane_z"):
            terrain.check(cfg)


def _plane_and_field_contacts(plane_z: float) -> tuple[int, int]:
    """Ground contact points on the plane and on the field, summed over 2 s, of 8 robots on
    the clipped heightfield (half its cells raised to z = 0) driven by PPO-like exploration
    noise: actions N(0, 1) clipped to [-1, 1], seed 0."""
    from a1_softmix.envs.batch import RobotBatch, allocate
    from tests.conftest import make_spec

    spec = make_spec("terrain=uneven", f"terrain.plane_z={plane_z}", num_envs=8)
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, 8, buf)
    rng = np.random.default_rng(0)
    on_plane = on_field = 0
    try:
        batch.reset_all()
        for _ in range(100):
            buf["action"][:] = np.clip(rng.normal(0.0, 1.0, buf["action"].shape), -1, 1)
            batch.step()
            for w, _ in batch.worlds:
                plane, field = w.ground
                for b in w.bodies:
                    on_plane += len(pb.getContactPoints(bodyA=b, bodyB=plane, physicsClientId=w.client))
                    on_field += len(pb.getContactPoints(bodyA=b, bodyB=field, physicsClientId=w.client))
    finally:
        batch.close()
    return on_plane, on_field


def test_a_plane_at_z0_touches_links_on_clipped_cells_a_second_time_and_one_below_rarely():
    at_zero, field_at_zero = _plane_and_field_contacts(0.0)
    below, field_below = _plane_and_field_contacts(-0.03)
    assert at_zero > 0.02 * field_at_zero  # measured: 108 plane against 1253 field contacts (2.5 ms)
    assert below <= 0.2 * at_zero  # measured: 0; only links more than 1 cm deep could reach it
    # the field still carries the robots; the two rollouts part chaotically once their plane
    # contacts differ (1253 vs 1282 on one CPU, 1282 vs 1527 on an AMD EPYC)
    assert abs(field_below - field_at_zero) < 0.3 * field_at_zero


def test_no_link_of_robots_driven_by_random_actions_sinks_2_cm_below_the_uneven_surface():
    """U(-1, 1) actions for 10 s (4 robots, seed 0) on the default uneven ground: the bottom
    of every link's bounding box stays within 2 cm of the lowest surface point under it
    (grid points of its footprint, one cell wider). Measured: 1.05 cm (16 robots: 1.53 cm;
    at the earlier 5 ms step, 4.0 cm)."""
    from a1_softmix.envs.batch import RobotBatch, allocate
    from a1_softmix.sim.world import spacing_extent
    from tests.conftest import make_spec

    spec = make_spec("terrain=uneven", num_envs=4)
    h = terrain.surface_heights(spec.terrain, 0.5 * spacing_extent(4, spec.sim.spacing) + spec.terrain.margin)
    n, g = h.shape[0], spec.terrain.grid
    cell = lambda v: int(np.floor(v / g + 0.5 * (n - 1)))  # noqa: E731 - grid index of a coordinate
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, 4, buf)
    rng = np.random.default_rng(0)
    deepest = 0.0
    try:
        batch.reset_all()
        for _ in range(500):
            buf["action"][:] = rng.uniform(-1.0, 1.0, buf["action"].shape)
            batch.step()
            for w, _ in batch.worlds:
                for b in w.bodies:
                    for link in range(-1, pb.getNumJoints(b, physicsClientId=w.client)):
                        lo, hi = pb.getAABB(b, link, physicsClientId=w.client)
                        rows = slice(max(cell(lo[1]) - 1, 0), cell(hi[1]) + 2)
                        cols = slice(max(cell(lo[0]) - 1, 0), cell(hi[0]) + 2)
                        deepest = max(deepest, h[rows, cols].min() - lo[2])
    finally:
        batch.close()
    assert deepest <= 0.02
