"""Leg kinematics checked against PyBullet's own forward kinematics of a1/a1.urdf.

Oracles: PyBullet (FK), central finite differences (Jacobian), the paper's IK formula
as printed (to show the l1 -> l0 correction matters), and hand-computed poses.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb
import pybullet_data
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from a1_softmix import kinematics, robot

L0, L1, L2 = 0.08505, 0.2, 0.2  # Table II, written out
# Trunk COM in the trunk frame (what getBasePositionAndOrientation reports).
TRUNK_COM = np.array([0.012731, 0.002186, 0.000515])


@pytest.fixture(scope="module")
def a1_fixed():
    """A1 in a DIRECT client, trunk frame fixed at the origin, identity orientation."""
    c = pb.connect(pb.DIRECT)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=c)
    b = pb.loadURDF(
        "a1/a1.urdf", [0, 0, 0], [0, 0, 0, 1], useFixedBase=True,
        flags=pb.URDF_USE_INERTIA_FROM_FILE, physicsClientId=c,
    )
    joints, links = {}, {}
    for j in range(pb.getNumJoints(b, physicsClientId=c)):
        info = pb.getJointInfo(b, j, physicsClientId=c)
        joints[info[1].decode()] = j
        links[info[12].decode()] = j
    yield c, b, joints, links
    pb.disconnect(c)


def _pybullet_toes_in_hip_frames(a1_fixed, q: np.ndarray) -> np.ndarray:
    """(12,) joint angles -> (4, 3) toe positions relative to each hip joint (world axes)."""
    c, b, joints, links = a1_fixed
    for name, v in zip(robot.JOINT_NAMES, q):
        pb.resetJointState(b, joints[name], float(v), physicsClientId=c)
    out = np.zeros((4, 3))
    for leg, name in enumerate(robot.LEGS):
        toe = pb.getLinkState(b, links[f"{name}_toe"], computeForwardKinematics=True, physicsClientId=c)[4]
        hip = pb.getLinkState(b, links[f"{name}_hip"], computeForwardKinematics=True, physicsClientId=c)[4]
        out[leg] = np.subtract(toe, hip)
    return out


def test_trunk_frame_is_at_origin_and_base_reports_the_trunk_com(a1_fixed):
    c, b, _, links = a1_fixed
    pos, orn = pb.getBasePositionAndOrientation(b, physicsClientId=c)
    np.testing.assert_allclose(pos, TRUNK_COM, atol=1e-9)
    np.testing.assert_allclose(orn, [0, 0, 0, 1], atol=1e-12)
    # so the hip joints sit at HIP_OFFSETS in the world (the trunk frame).
    for leg, name in enumerate(robot.LEGS):
        hip = pb.getLinkState(b, links[f"{name}_hip"], computeForwardKinematics=True, physicsClientId=c)[4]
        np.testing.assert_allclose(hip, robot.HIP_OFFSETS[leg], atol=1e-6)


def test_leg_fk_matches_pybullet_forward_kinematics_at_random_joint_angles(a1_fixed):
    rng = np.random.default_rng(1)
    worst = 0.0
    for q in rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER, size=(60, 12)):
        expected = _pybullet_toes_in_hip_frames(a1_fixed, q)
        got = kinematics.leg_fk(q)
        worst = max(worst, np.abs(got - expected).max())
    assert worst < 1e-6, worst


def test_leg_fk_matches_pybullet_with_hip_offsets_relative_to_the_trunk_frame(a1_fixed):
    """Same check with the hip taken from robot.HIP_OFFSETS, the trunk frame from the COM."""
    c, b, joints, links = a1_fixed
    rng = np.random.default_rng(2)
    com = np.asarray(pb.getBasePositionAndOrientation(b, physicsClientId=c)[0])
    trunk_origin = com - TRUNK_COM
    for q in rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER, size=(20, 12)):
        for name, v in zip(robot.JOINT_NAMES, q):
            pb.resetJointState(b, joints[name], float(v), physicsClientId=c)
        got = kinematics.leg_fk(q)
        for leg, name in enumerate(robot.LEGS):
            toe = pb.getLinkState(b, links[f"{name}_toe"], computeForwardKinematics=True, physicsClientId=c)[4]
            expected = np.asarray(toe) - trunk_origin - robot.HIP_OFFSETS[leg]
            np.testing.assert_allclose(got[leg], expected, atol=1e-6)


def test_leg_fk_is_vectorised_over_leading_batch_axes():
    rng = np.random.default_rng(3)
    q = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER, size=(2, 5, 12))
    p = kinematics.leg_fk(q)
    assert p.shape == (2, 5, 4, 3)
    np.testing.assert_array_equal(p[1, 3], kinematics.leg_fk(q[1, 3]))


def test_standing_pose_puts_each_toe_below_its_thigh_joint():
    p = kinematics.leg_fk(np.tile([0.0, 0.9, -1.8], 4))
    # d = 0.2 cos 0.9 + 0.2 cos(-0.9) = 0.4 cos 0.9 = 0.248644
    side = np.array([-1.0, 1.0, -1.0, 1.0])  # FR, FL, RR, RL
    expected = np.stack([np.zeros(4), side * 0.08505, np.full(4, -0.248644)], axis=-1)
    np.testing.assert_allclose(p, expected, atol=1e-6)
    np.testing.assert_allclose(p[:, 2], -0.2486, atol=1e-4)


def _joint_samples_in_ik_identity_region(n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Joint samples within limits and their toes; mask of legs whose toe is >= l0 below
    the hip (within reach by construction)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER, size=(n, 12))
    p = kinematics.leg_fk(q)
    ok = (-p[..., 2] >= L0) & (np.linalg.norm(p, axis=-1) <= np.sqrt(L0**2 + (L1 + L2) ** 2))
    return p, ok


def test_leg_ik_round_trip_reproduces_reachable_toe_positions():
    p, ok = _joint_samples_in_ik_identity_region(4000, seed=4)
    assert ok.sum() > 1000  # enough samples actually tested
    p_back = kinematics.leg_fk(kinematics.leg_ik(p))
    err = np.linalg.norm(p_back - p, axis=-1)
    assert err[ok].max() < 1e-6, err[ok].max()


def _paper_ik_as_printed(p_hip: np.ndarray) -> np.ndarray:
    """The paper's Sec. III.C formula verbatim, incl. its typo: l1 in θ0's second atan2.

    Paper frame x right, y down, z forward; A1 joints = (θ0, -θ1, -θ2); θ0 wrapped.
    The remap (y >= l0, inside full reach) as printed. Left legs use -l1, right +l1.
    """
    x, y, z = -p_hip[..., 1], -p_hip[..., 2], p_hip[..., 0]
    y = np.maximum(y, L0)
    reach = np.sqrt(L0**2 + L1**2 + L2**2 + 2 * L1 * L2)
    n = np.sqrt(x * x + y * y + z * z)
    s = np.where(n > reach, reach / n, 1.0)
    x, y, z = x * s, y * s, z * s
    D = np.clip((x * x + y * y + z * z - L0**2 - L1**2 - L2**2) / (2 * L1 * L2), -1, 1)
    th2 = -np.arctan2(-np.sqrt(1 - D * D), D)
    r = np.sqrt(np.maximum(x * x + y * y - L0**2, 0.0))
    th1 = np.arctan2(z, r) - np.arctan2(L2 * np.sin(th2), L1 + L2 * np.cos(th2))
    left = np.array([False, True, False, True])  # FR, FL, RR, RL
    th0 = -np.arctan2(-y, x) - np.arctan2(r, np.where(left, -L1, L1))  # <- printed l1
    th0 = np.mod(th0 + np.pi, 2 * np.pi) - np.pi
    return np.stack([th0, -th1, -th2], axis=-1).reshape(*p_hip.shape[:-2], 12)


def test_paper_ik_as_printed_misses_the_target_while_the_corrected_ik_is_exact():
    p, ok = _joint_samples_in_ik_identity_region(2000, seed=5)
    # keep robots whose four legs are all in the identity region
    rows = ok.all(axis=1)
    p = p[rows]
    assert len(p) > 20
    printed = np.linalg.norm(kinematics.leg_fk(_paper_ik_as_printed(p)) - p, axis=-1)
    ours = np.linalg.norm(kinematics.leg_fk(kinematics.leg_ik(p)) - p, axis=-1)
    assert printed.max() > 0.01, printed.max()  # the typo lands centimetres off
    assert ours.max() < 1e-6, ours.max()


def test_paper_ik_as_printed_is_off_at_the_table2_box_centre():
    """Hip-frame target (0, 0, -0.25): the printed θ0 rolls the leg the wrong way."""
    p = np.tile([0.0, 0.0, -0.25], (4, 1))
    printed = np.linalg.norm(kinematics.leg_fk(_paper_ik_as_printed(p)) - p, axis=-1)
    ours = np.linalg.norm(kinematics.leg_fk(kinematics.leg_ik(p)) - p, axis=-1)
    assert printed.min() > 0.01
    assert ours.max() < 1e-6


def test_leg_jacobian_matches_central_finite_differences_of_leg_fk():
    rng = np.random.default_rng(6)
    q = rng.uniform(robot.JOINT_LOWER, robot.JOINT_UPPER, size=(25, 12))
    J = kinematics.leg_jacobian(q)
    assert J.shape == (25, 4, 3, 3)
    h = 1e-6
    for leg in range(4):
        for j in range(3):
            dq = np.zeros(12)
            dq[3 * leg + j] = h
            fd = (kinematics.leg_fk(q + dq) - kinematics.leg_fk(q - dq))[:, leg] / (2 * h)
            np.testing.assert_allclose(J[:, leg, :, j], fd, atol=1e-8)
            # other legs do not move
            others = [k for k in range(4) if k != leg]
            np.testing.assert_allclose(
                (kinematics.leg_fk(q + dq) - kinematics.leg_fk(q - dq))[:, others], 0.0, atol=1e-15
            )


def test_leg_jacobian_at_standing_pose_by_hand():
    J = kinematics.leg_jacobian(np.tile([0.0, 0.9, -1.8], 4))
    c, s = np.cos(0.9), np.sin(0.9)
    d = 0.4 * c
    for leg, side in enumerate([-1.0, 1.0, -1.0, 1.0]):
        expected = np.array(
            [
                [0.0, -0.2 * c - 0.2 * c, -0.2 * c],  # dx/dq: -l1 c1 - l2 c12, -l2 c12
                [d, 0.0, 0.0],  # dy/dq0 = -s l0 sin0 + d cos0
                [side * 0.08505, -(-0.2 * s + 0.2 * s), -(0.2 * s)],  # dz: s l0, -dd1, -dd2
            ]
        )
        np.testing.assert_allclose(J[leg], expected, atol=1e-12)


_any_float = st.floats(allow_nan=True, allow_infinity=True, width=64)
_special = st.sampled_from([np.nan, np.inf, -np.inf, 1e308, -1e308, 1e-310, 0.0, -0.0, 0.4, 0.08505])


@settings(max_examples=200, deadline=None)
@given(
    p=hnp.arrays(
        np.float64,
        hnp.array_shapes(min_dims=0, max_dims=2, min_side=1, max_side=3).map(lambda s: (*s, 4, 3)),
        elements=st.one_of(_any_float, _special),
    )
)
def test_ik_is_total_for_any_float_input(p):
    q = kinematics.leg_ik(p)
    assert q.shape == (*p.shape[:-2], 12)
    assert np.all(np.isfinite(q))
    assert np.all(q >= robot.JOINT_LOWER) and np.all(q <= robot.JOINT_UPPER)


def test_ik_is_total_at_exact_full_reach():
    """D rounds to 1 + 2e-16 at full reach; the sqrt must not go NaN."""
    reach = np.sqrt(L0**2 + (L1 + L2) ** 2)
    dirs = np.random.default_rng(7).normal(size=(1000, 4, 3))
    dirs[..., 2] = -np.abs(dirs[..., 2])
    p = reach * dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)
    q = kinematics.leg_ik(p)
    assert np.all(np.isfinite(q))
