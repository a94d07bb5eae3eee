"""Physics sanity figures: hand-computed traces, energy against physics, and the bounds."""

from __future__ import annotations

import numpy as np
import pybullet as pb

from a1_softmix import robot
from a1_softmix.sanity import (COL, ENERGY_TOL_J, FIELDS, Recorder, energy_excess, net_speed, real_speed,
                               summarize,
                               violations)
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import SimConfig, make_world

DT = SimConfig().dt  # [s]
DECIMATION = SimConfig().decimation


def test_real_speed_on_a_straight_line_is_distance_over_time_from_the_settle_time_to_the_last_valid_step():
    T, dt = 100, 0.02
    t = np.arange(T) * dt
    xy = np.zeros((T, 2, 2))
    xy[:, 0, 0] = 3.0 * t  # 3 m/s along x
    xy[:, 1, 0], xy[:, 1, 1] = 0.6 * t, 0.8 * t  # 1 m/s diagonally
    valid = np.ones((T, 2), bool)
    valid[60:, 1] = False  # robot 1 fell at step 59
    np.testing.assert_allclose(real_speed(xy, valid, dt, settle_s=0.4), [3.0, 1.0])
    valid[30:, 1] = False  # less than 0.5 s after settling: no figure
    assert np.isnan(real_speed(xy, valid, dt, settle_s=0.4)[1])


def test_real_speed_of_a_robot_running_a_circle_is_its_path_speed_not_its_chord():
    """6 m/s on a circle of 11 m radius (dash/flat/hybrid seed 3's figures): 0.545 rad/s, so
    from 1 s to 20 s the trunk sweeps 10.36 rad; the chord is 2·11·|sin(10.36/2)| = 19.62 m
    over 19 s = 1.033 m/s, the path 6 m/s (less 5e-6 of it for the 20 ms polygon)."""
    T, dt, R, v = 1001, 0.02, 11.0, 6.0
    phi = v / R * np.arange(T) * dt
    xy = np.stack([R * np.sin(phi), R * (1.0 - np.cos(phi))], axis=-1)[:, None, :]  # (T, 1, 2)
    valid = np.ones((T, 1), bool)
    np.testing.assert_allclose(real_speed(xy, valid, dt), [6.0], rtol=1e-5)
    np.testing.assert_allclose(net_speed(xy, valid, dt), [19.620186 / 19.0], rtol=1e-6)
    assert violations(summarize(_circle_trace(xy, T), valid, dt, 100.0, np.full(12, 21.0))) == ["real_speed_m_s"]


def _circle_trace(xy: np.ndarray, T: int) -> np.ndarray:
    trace = np.zeros((T, 1, len(FIELDS)))
    trace[..., COL["x"]], trace[..., COL["y"]] = xy[..., 0], xy[..., 1]
    return trace


def test_energy_excess_is_gain_minus_motor_work_per_window():
    energy = np.array([[0.0], [1.0], [3.0], [3.0], [10.0]])  # after steps 0..4
    work = np.array([[9.0], [0.5], [0.5], [0.0], [2.0]])  # during steps 0..4
    valid = np.ones((5, 1), bool)
    # windows of 2 steps from the end of step 0: (0 -> 2) gain 3, work 1 -> +2; (2 -> 4) gain 7, work 2 -> +5
    np.testing.assert_allclose(energy_excess(energy, work, valid, 2), [2.0, 5.0])
    valid[4] = False  # the episode ended at step 3: the second window is incomplete
    np.testing.assert_allclose(energy_excess(energy, work, valid, 2), [2.0])


def test_summarize_turns_a_hand_made_trace_into_the_metrics_figures_over_valid_steps_only():
    T, dt = 100, 0.02
    tr = np.zeros((T, 2, len(FIELDS)))
    valid = np.ones((T, 2), bool)
    valid[60:, 1] = False  # robot 1 fell at step 59: its later rows are garbage
    tr[60:, 1, :] = 1e3
    c = {k: (slice(None), 0, COL[k]) for k in FIELDS}  # robot 0's column of each field
    r1 = {k: (slice(0, 60), 1, COL[k]) for k in FIELDS}
    tr[c["x"]] = np.arange(T) * dt * 1.0  # 1 m/s; robot 1 ends within 0.5 s of settling: no speed
    tr[c["joint_speed"]], tr[r1["joint_speed"]] = 10.0, 5.0
    tr[7, 0, COL["joint_speed"]] = 30.0  # one step in 160: below the 99th percentile
    tr[c["joint_speed_unclamped"]], tr[r1["joint_speed_unclamped"]] = 12.0, 5.0  # before a clamp
    tr[20:28, 0, COL["at_clamp"]] = 1.0  # 8 of 160 valid steps
    tr[c["peak_power"]] = 100.0
    tr[10, 0, COL["peak_power"]] = 500.0
    tr[c["pos_work"]], tr[r1["pos_work"]] = 2.0, 1.0  # [J] per step
    tr[c["off_curve_work"]] = 0.2
    tr[c["energy"]] = 2.0 * np.arange(T) + 5.0 * (np.arange(T) >= 60)  # = its work, plus 5 J from nowhere
    tr[r1["energy"]] = 3.0
    tr[c["penetration"]], tr[r1["penetration"]] = 0.001, 0.001
    tr[5, 1, COL["penetration"]] = 0.05
    tr[c["slip_sum"]], tr[c["stance"]], tr[r1["stance"]] = 0.4, 2.0, 4.0
    tr[c["contacts"]], tr[r1["contacts"]], tr[r1["nontoe"]] = 4.0, 4.0, 1.0
    m = summarize(tr, valid, dt, peak_power_w=175.9, velocity_limit=np.full(12, 21.0))
    expected = {
        "real_speed_m_s": 1.0, "real_speed_max_m_s": 1.0, "net_speed_m_s": 1.0,
        "joint_speed_p99_rad_s": 10.0, "joint_speed_unclamped_p99_rad_s": 12.0,
        "joint_speed_at_clamp_share": 8 / 160,
        "motor_power_peak_w": 500.0, "motor_power_peak_ratio": 500.0 / 175.9,
        "motor_power_mean_w": (100 * 2.0 + 60 * 1.0) / 160 / dt,  # 81.25 W
        "motor_work_off_curve_share": 100 * 0.2 / (100 * 2.0 + 60 * 1.0),
        "penetration_p99_m": 0.001, "penetration_max_m": 0.05,
        "foot_slip_m_s": 100 * 0.4 / (100 * 2.0 + 60 * 4.0),
        "nontoe_contact_share": 60 / (160 * 4.0),
        # 25-step windows: robot 0 at 0, 25, 50 (+5 J in the last), robot 1 at 0, 25 (-25 J each)
        "energy_excess_max_j": 5.0, "energy_excess_window_share": 1 / 5,
    }
    assert all(np.isclose(m[k], v) for k, v in expected.items()), {k: (m[k], v) for k, v in expected.items()}
    # 7.7% of the work beyond the curve, 2.8x the curve's peak power, 5 J from nowhere
    assert m["sanity_violations"] == ["motor_work_off_curve_share", "motor_power_peak_ratio", "energy_excess_max_j"]


def test_violations_name_each_broken_bound_and_ignore_missing_figures():
    ok = {"real_speed_m_s": 1.0, "joint_speed_p99_rad_s": 21.0, "penetration_p99_m": 0.005,
          "energy_excess_max_j": -3.0}
    assert violations(ok) == []
    bad = dict(ok, real_speed_m_s=9.7, penetration_p99_m=0.057)
    assert violations(bad) == ["real_speed_m_s", "penetration_p99_m"]
    assert violations({"real_speed_m_s": float("nan")}) == []


def test_off_curve_work_is_the_power_beyond_the_motor_curve_at_the_speed_reached():
    """Stall torque (allowed at the substep's start, at rest) while the joint ends the substep
    at half its no-load speed: 33.5 x 10.5 = 351.75 W given, the curve allows 16.75 x 10.5 =
    175.875 W there; a joint inside its curve adds nothing."""
    rec = Recorder(1, Actuator(ActuatorConfig()), DT)
    rec.start()
    tau, dq = np.zeros((1, 12)), np.zeros((1, 12))
    tau[0, :2], dq[0, :2] = 33.5, 10.5  # joint 0 and 1 off the curve
    tau[0, 2], dq[0, 2] = 10.0, 10.5  # joint 2 inside it (10 < 16.75 N·m)
    tau[0, 3], dq[0, 3] = -33.5, -21.0  # backwards at no-load speed: no torque left
    rec.substep(tau, dq)
    np.testing.assert_allclose(rec.acc[0, COL["off_curve_work"]], (2 * 175.875 + 33.5 * 21.0) * DT)
    np.testing.assert_allclose(rec.acc[0, COL["pos_work"]], (2 * 351.75 + 105.0 + 33.5 * 21.0) * DT)


def _motors_off_trace(z0: float, seconds: float):
    """Sanity rows (steps, F) of one robot released at trunk height z0 with zero torque."""
    w = make_world(np.array([0]), 1, SimConfig(), TerrainConfig(), Actuator(ActuatorConfig()))
    w.reset_robots([0], [[0, 0, z0]], [[0, 0, 0, 1]], robot.DEFAULT_JOINT_POS[None])
    rec = Recorder(1, Actuator(ActuatorConfig()), DT)
    q, dq, rows = np.zeros((1, 12)), np.zeros((1, 12)), []
    out = np.zeros((1, len(FIELDS)))
    try:
        for _ in range(int(round(seconds / (DT * DECIMATION)))):
            rec.start()
            for _ in range(DECIMATION):
                w.apply_torques(np.zeros((1, 12)))
                w.step()
                w.read_joints(q, dq)
                rec.substep(np.zeros((1, 12)), dq)
            rec.finish([(w, slice(0, 1))], out)
            rows.append(out[0].copy())
    finally:
        w.close()
    return np.array(rows)


def test_mechanical_energy_is_conserved_in_free_fall():
    """Oracle: no contact and no torque, so kinetic + potential stays constant while the
    robot falls for 0.2 s (h = g t²/2 = 0.196 m: m g h = 24 J turns kinetic). Two losses are
    PyBullet's: its default link damping (0.04) and the semi-implicit Euler step, which loses
    m g² dt²/2 = 3.8 mJ a step (80 steps of 2.5 ms: 0.3 J). Allow 3% of the 24 J (measured
    2.4%; with damping off, the step's 0.27 J alone)."""
    tr = _motors_off_trace(1.3, 0.2)  # toes reach the ground only after 0.45 s
    e = tr[:, COL["energy"]]
    assert np.abs(e - e[0]).max() < 0.03 * 12.458 * robot.GRAVITY**2 * 0.2**2 / 2


def test_a_robot_dropped_with_its_motors_off_creates_no_energy_in_any_half_second():
    tr = _motors_off_trace(robot.STANDING_HEIGHT + 0.3, 4.0)
    assert tr[:, COL["pos_work"]].max() == 0.0
    excess = energy_excess(tr[:, [COL["energy"]]], tr[:, [COL["pos_work"]]], np.ones((len(tr), 1), bool), 25)
    assert excess.max() <= ENERGY_TOL_J
    e = tr[:, COL["energy"]]
    assert e[-1] < e[0] - 30.0  # the drop's 0.3 m x m g went into the ground


def test_energy_noise_of_a_robot_at_rest_is_far_below_the_audit_tolerance():
    """The tolerance's derivation (sanity.ENERGY_TOL_J): lying still after the drop, the
    energy moves by less than a tenth of it from one half second to the next."""
    tr = _motors_off_trace(robot.STANDING_HEIGHT + 0.3, 5.0)
    e = tr[-100:, COL["energy"]]  # the last 2 s: at rest
    assert np.abs(e[25:] - e[:-25]).max() < ENERGY_TOL_J / 10


def test_the_world_reports_the_depth_it_was_sunk_to_and_which_contacts_are_not_toes():
    """A robot lowered d below touching the ground (the gap from PyBullet's closest points):
    the deepest contact is d; at 2 cm the calves touch as well, and held there every toe pushes."""
    w = make_world(np.array([0]), 1, SimConfig(), TerrainConfig(), Actuator(ActuatorConfig()))
    b, c = w.bodies[0], w.client
    rows = np.zeros((1, len(FIELDS)))
    try:
        w.reset_robots([0], [[0, 0, 1.0]], [[0, 0, 0, 1]], robot.DEFAULT_JOINT_POS[None])
        gap = min(cp[8] for g in w.ground for cp in pb.getClosestPoints(b, g, 2.0, physicsClientId=c))
        for depth, contacts, nontoe in ((0.005, 3, 0), (0.02, 12, 8)):  # 3 toes; 4 toes + 2 points per calf
            z = 1.0 - gap - depth
            w.reset_robots([0], [[0, 0, z]], [[0, 0, 0, 1]], robot.DEFAULT_JOINT_POS[None])
            pb.performCollisionDetection(physicsClientId=c)
            w.read_sanity(rows)
            r = {k: rows[0, COL[k]] for k in FIELDS}
            assert abs(r["penetration"] - depth) < 1e-6 and (r["contacts"], r["nontoe"]) == (contacts, nontoe), r
            assert r["stance"] == 0  # no contact force solved yet
        pb.createConstraint(b, -1, -1, -1, pb.JOINT_FIXED, [0, 0, 0], [0, 0, 0], [0, 0, z], physicsClientId=c)
        w.step()
        w.read_sanity(rows)
        assert rows[0, COL["stance"]] == 4 and rows[0, COL["slip_sum"]] < 0.05
        assert abs(rows[0, COL["x"]]) < 1e-6 and abs(rows[0, COL["y"]]) < 1e-6
    finally:
        w.close()
