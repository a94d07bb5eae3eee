"""Quaternion helpers: hand-computed rotations, and scipy's Rotation as an independent oracle."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from a1_softmix.rotations import matrix_to_rpy, quat_to_matrix, rotate_inverse, yaw_quat


def test_quarter_turn_about_z_maps_body_x_onto_world_y():
    s = np.sqrt(0.5)
    R = quat_to_matrix((0.0, 0.0, s, s))  # +90 deg about z
    expected = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    np.testing.assert_allclose(R, expected, atol=1e-15)
    np.testing.assert_allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)


def test_half_turn_about_x_flips_y_and_z():
    R = quat_to_matrix(np.array([1.0, 0.0, 0.0, 0.0]))
    np.testing.assert_allclose(R, np.diag([1.0, -1.0, -1.0]), atol=1e-15)


def test_identity_quaternion_gives_the_identity_matrix():
    np.testing.assert_array_equal(quat_to_matrix([0.0, 0.0, 0.0, 1.0]), np.eye(3))


def test_matrix_matches_scipy_for_random_quaternions_with_leading_axes():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(5, 7, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    R = quat_to_matrix(q)
    assert R.shape == (5, 7, 3, 3)
    oracle = Rotation.from_quat(q.reshape(-1, 4)).as_matrix().reshape(5, 7, 3, 3)  # scipy: (x, y, z, w)
    np.testing.assert_allclose(R, oracle, atol=1e-12)


def test_rotate_inverse_is_the_transposed_matrix():
    rng = np.random.default_rng(1)
    q = rng.normal(size=(16, 4))
    q /= np.linalg.norm(q, axis=-1, keepdims=True)
    v = rng.normal(size=(16, 3))
    expected = np.einsum("nji,nj->ni", quat_to_matrix(q), v)
    np.testing.assert_allclose(rotate_inverse(q, v), expected, atol=1e-12)


def test_rpy_of_a_hand_built_rotation():
    # Rz(0.3) Ry(-0.2) Rx(0.1): scipy's extrinsic "xyz" is the same Z-Y-X product.
    R = Rotation.from_euler("xyz", [0.1, -0.2, 0.3]).as_matrix()
    np.testing.assert_allclose(matrix_to_rpy(R[None])[0], [0.1, -0.2, 0.3], atol=1e-12)


@pytest.mark.parametrize("yaw", [0.0, 0.7, -2.5])
def test_yaw_quat_rotates_about_z_by_yaw(yaw):
    R = quat_to_matrix(yaw_quat(yaw))
    c, s = np.cos(yaw), np.sin(yaw)
    np.testing.assert_allclose(R, [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(matrix_to_rpy(R), [0.0, 0.0, yaw], atol=1e-12)


def test_rotate_is_the_matrix_and_quat_mul_composes_rotations():
    from a1_softmix.rotations import quat_mul, rotate

    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(2, 6, 4))
    a /= np.linalg.norm(a, axis=-1, keepdims=True)
    b /= np.linalg.norm(b, axis=-1, keepdims=True)
    v = rng.normal(size=(6, 3))
    np.testing.assert_allclose(rotate(a, v), np.einsum("nij,nj->ni", quat_to_matrix(a), v), atol=1e-12)
    # a ⊗ b rotates by b first, then by a
    np.testing.assert_allclose(quat_to_matrix(quat_mul(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-12)
    # a quarter turn about z twice is a half turn: (0, 0, 1, 0)
    q = np.array([0.0, 0.0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    np.testing.assert_allclose(quat_mul(q, q), [0.0, 0.0, 1.0, 0.0], atol=1e-12)
