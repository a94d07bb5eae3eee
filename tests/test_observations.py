"""The policy observation (the paper's Table I): layout, frames, scales, robustness."""

from __future__ import annotations

import numpy as np
import pytest

from a1_softmix import observations as obs
from a1_softmix.observations import ObsInputs

STAND = np.tile([0.0, 0.9, -1.8], 4)
WEIGHT = 12.458 * 9.81  # URDF total mass × g = 122.21298 N


def _inputs(n=1, quat=(0, 0, 0, 1), lin=(0, 0, 0), ang=(0, 0, 0), cmd=(0, 0, 0), q_hist=None, dq=None, force=None):
    return ObsInputs(
        base_quat=np.tile(np.asarray(quat, dtype=float), (n, 1)),
        lin_vel_w=np.tile(np.asarray(lin, dtype=float), (n, 1)),
        ang_vel_w=np.tile(np.asarray(ang, dtype=float), (n, 1)),
        command=np.tile(np.asarray(cmd, dtype=float), (n, 1)),
        q_hist=np.tile(STAND, (n, 4, 1)) if q_hist is None else q_hist,
        dq=np.zeros((n, 12)) if dq is None else dq,
        foot_force_w=np.zeros((n, 4, 3)) if force is None else force,
    )


YAW90 = (0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4))  # +90° about z


def _part(o, name):
    return o[:, obs.layout()[name]]


def test_layout_is_table_one_in_order():
    lay = obs.layout()
    assert list(lay) == [
        "base_lin_vel", "base_ang_vel", "projected_gravity", "command",
        "joint_pos_history", "joint_vel", "foot_contact_force",
    ]
    dims = [sl.stop - sl.start for sl in lay.values()]
    assert dims == [3, 3, 3, 3, 48, 12, 12]
    starts = [sl.start for sl in lay.values()]
    assert starts == [0, 3, 6, 9, 12, 60, 72]
    assert obs.OBS_DIM == 84
    o = obs.compute(_inputs(n=5))
    assert o.shape == (5, 84) and o.dtype == np.float32


def test_yawed_robot_moving_along_world_x_sees_velocity_along_minus_body_y():
    o = obs.compute(_inputs(quat=YAW90, lin=(1.0, 0.0, 0.0)))
    np.testing.assert_allclose(_part(o, "base_lin_vel")[0], [0.0, -2.0, 0.0], atol=1e-6)  # (0, -1, 0) × 2.0


def test_angular_velocity_is_in_the_body_frame_scaled_by_a_quarter():
    # pitched +90° about y: body x = world -z, body z = world +x
    pitch90 = (0.0, np.sin(np.pi / 4), 0.0, np.cos(np.pi / 4))
    o = obs.compute(_inputs(quat=pitch90, ang=(0.0, 0.0, 2.0)))
    np.testing.assert_allclose(_part(o, "base_ang_vel")[0], [-0.5, 0.0, 0.0], atol=1e-6)  # (-2, 0, 0) × 0.25


def test_projected_gravity_for_identity_is_straight_down():
    o = obs.compute(_inputs())
    np.testing.assert_allclose(_part(o, "projected_gravity")[0], [0.0, 0.0, -1.0], atol=1e-7)


def test_projected_gravity_of_a_robot_rolled_onto_its_side():
    # rolled +90° about x (body y points up): R^T (0, 0, -1) = (0, -1, 0)
    roll90 = (np.sin(np.pi / 4), 0.0, 0.0, np.cos(np.pi / 4))
    o = obs.compute(_inputs(quat=roll90))
    np.testing.assert_allclose(_part(o, "projected_gravity")[0], [0.0, -1.0, 0.0], atol=1e-6)
    # yaw does not change it
    o = obs.compute(_inputs(quat=YAW90))
    np.testing.assert_allclose(_part(o, "projected_gravity")[0], [0.0, 0.0, -1.0], atol=1e-6)


def test_command_is_scaled_two_two_and_a_quarter():
    o = obs.compute(_inputs(cmd=(1.2, -0.4, 0.4)))
    np.testing.assert_allclose(_part(o, "command")[0], [2.4, -0.8, 0.1], atol=1e-6)


def test_joint_position_history_is_relative_to_the_stand_newest_first():
    q_hist = np.tile(STAND, (1, 4, 1))
    for k in range(4):  # history slot k (0 = newest) offset by 0.1 (k + 1)
        q_hist[0, k] += 0.1 * (k + 1)
    o = obs.compute(_inputs(q_hist=q_hist))
    h = _part(o, "joint_pos_history")[0].reshape(4, 12)
    np.testing.assert_allclose(h, np.repeat([[0.1], [0.2], [0.3], [0.4]], 12, axis=1), atol=1e-6)


def test_joint_velocity_is_scaled_by_a_twentieth():
    dq = np.arange(12, dtype=float)[None]
    o = obs.compute(_inputs(dq=dq))
    np.testing.assert_allclose(_part(o, "joint_vel")[0], 0.05 * np.arange(12), atol=1e-6)


def test_contact_forces_are_divided_by_the_robot_weight_in_the_body_frame():
    force = np.zeros((1, 4, 3))
    force[0, 0] = [0.0, 0.0, WEIGHT]  # FR carries the whole weight
    force[0, 2] = [0.5 * WEIGHT, 0.0, 0.25 * WEIGHT]  # RR pushed along world +x
    o = obs.compute(_inputs(force=force))
    f = _part(o, "foot_contact_force")[0].reshape(4, 3)
    np.testing.assert_allclose(f, [[0, 0, 1.0], [0, 0, 0], [0.5, 0, 0.25], [0, 0, 0]], atol=1e-6)
    # yawed +90°: world +x is body -y
    o = obs.compute(_inputs(quat=YAW90, force=force))
    f = _part(o, "foot_contact_force")[0].reshape(4, 3)
    np.testing.assert_allclose(f[2], [0.0, -0.5, 0.25], atol=1e-6)
    np.testing.assert_allclose(f[0], [0.0, 0.0, 1.0], atol=1e-6)


def test_robots_are_independent_rows():
    x = _inputs(n=2)
    x.lin_vel_w[1] = [0.5, 0.0, 0.0]
    o = obs.compute(x)
    np.testing.assert_allclose(o[0], obs.compute(_inputs())[0])
    np.testing.assert_allclose(_part(o, "base_lin_vel")[1], [1.0, 0.0, 0.0], atol=1e-6)


def _random_inputs(n: int, values: np.ndarray, seed: int = 0) -> ObsInputs:
    rng = np.random.default_rng(seed)

    def fill(shape):
        return rng.choice(values, size=shape)

    return ObsInputs(fill((n, 4)), fill((n, 3)), fill((n, 3)), fill((n, 3)), fill((n, 4, 12)), fill((n, 12)),
                     fill((n, 4, 3)))


def test_non_finite_inputs_give_finite_float32():
    n = 8
    x = _random_inputs(n, np.array([np.nan, np.inf, -np.inf, 0.5, -1.0]))
    x.base_quat[0] = [np.nan, 0.0, 0.0, 1.0]  # a NaN orientation alone
    x.dq[1, 3] = np.inf
    with np.errstate(all="ignore"):
        o = obs.compute(x)
    assert o.dtype == np.float32 and o.shape == (n, 84)
    assert np.all(np.isfinite(o))


def test_a_nan_entry_is_zeroed_without_touching_the_rest_of_the_row():
    x = _inputs(lin=(1.0, 0.0, 0.0))
    x.dq[0, 5] = np.nan
    o = obs.compute(x)
    assert _part(o, "joint_vel")[0, 5] == 0.0
    np.testing.assert_allclose(_part(o, "base_lin_vel")[0], [2.0, 0.0, 0.0], atol=1e-7)


def test_huge_finite_inputs_give_finite_float32():
    x = _inputs()
    x.dq[0, 0] = 1e40  # 0.05 × 1e40 = 5e38 > float32 max
    x.command[0, 0] = 1e308
    with np.errstate(all="ignore"):
        o = obs.compute(x)
    assert np.all(np.isfinite(o))
