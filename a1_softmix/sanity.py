"""Physics sanity: figures that catch a simulator exploit a body-frame velocity hides.

A real A1 runs at most about 3.3 m/s, turns each joint at most at its motor's speed, does
not sink into the ground and gains no mechanical energy its motors did not give. Every
evaluation records, per robot and policy step, the columns of ``FIELDS`` (``Recorder``
fills them inside the worker); ``summarize`` turns those traces into the figures of
metrics.json and ``violations`` says which bound a policy breaks.
"""

from __future__ import annotations

import numpy as np

# One column per robot and policy step (the buffer "sanity", float64).
FIELDS = (
    "x", "y",  # trunk COM, world frame [m]
    "joint_speed",  # fastest |dq| over joints and substeps [rad/s]
    # the same before the engine's joint speed clamp (World.read_unclamped_speed): what the
    # physics integrated; PyBullet clamps inside its step, so there it is the clamped speed
    "joint_speed_unclamped",
    "at_clamp",  # 1 if a joint sat at the engine's clamp at some substep of this step
    "joint_speed_ratio",  # the same as a fraction of each joint's velocity limit
    "pos_work",  # motors' positive work this step, Σ_substeps Σ_j max(0, τ_j dq_j) dt [J]
    "peak_power",  # largest positive motor power summed over joints at one substep [W]
    # positive work beyond the motor curve at the speed the joint really moved, Σ max(0,
    # τ dq - P_max(dq)) dt [J]: the torque limit is taken at the substep's start speed, so a
    # joint that speeds up within a substep gets more power than its motor has
    "off_curve_work",
    "energy",  # mechanical energy after the step: kinetic + potential of every link [J]
    "penetration",  # deepest ground contact this step, depth below the surface >= 0 [m]
    "slip_sum", "stance",  # Σ horizontal contact-point speed of toes pushing > 1 N [m/s], their count
    "contacts", "nontoe",  # ground contact points, and those not on a toe
)
COL = {name: i for i, name in enumerate(FIELDS)}

WINDOW_S = 0.5  # energy audit window
SETTLE_S = 1.0  # real speed is measured from here on (the start's drop is not travel)
# Energy the audit forgives per window [J]. A robot lying at rest with its motors off
# (tests/test_sanity.py measures it) shows window-to-window energy noise below 0.05 J;
# 12.46 kg x 9.81 m/s² x 5 mm = 0.61 J also covers a contact depenetrating a few mm,
# which PyBullet does by pushing bodies out, not by motor work.
ENERGY_TOL_J = 0.6

# A real A1's joint speed [rad/s] (conf/actuator/a1_motor.yaml, from the spec sheet): the bound
# holds under every actuator model, so a policy trained or replayed under `ideal` is caught too.
A1_JOINT_SPEED = 21.0

# The bounds a policy of a real A1 stays inside.
BOUNDS = {
    "real_speed_m_s": 4.0,  # A1 top speed ~3.3 m/s
    "joint_speed_p99_rad_s": 1.01 * A1_JOINT_SPEED,  # 1% slack for PyBullet's clamp read-out
    "joint_speed_unclamped_p99_rad_s": 1.01 * A1_JOINT_SPEED,
    # a motor held on its curve gives at most 5% of its positive work beyond it (time
    # discretisation), and never more power than the curve's peak (1% slack)
    "motor_work_off_curve_share": 0.05,
    "motor_power_peak_ratio": 1.01,
    "penetration_p99_m": 0.02,
    "energy_excess_max_j": ENERGY_TOL_J,
}


class Recorder:
    """Fills the ``sanity`` buffer (n, len(FIELDS)) of one batch of robots.

    ``substep`` runs after each physics substep with the applied torque; ``finish`` after
    the policy step's last one, reading the worlds once.
    """

    def __init__(self, n: int, motors, dt: float):
        """motors: the ``sim.actuator.Actuator`` that applied the torques."""
        self.motors = motors
        self.vlim = np.asarray(motors.velocity_limit, dtype=float)
        self.dt = dt
        self.acc = np.zeros((n, len(FIELDS)))

    def start(self) -> None:
        self.acc[:] = 0.0

    def substep(self, tau: np.ndarray, dq: np.ndarray, unclamped: np.ndarray | None = None) -> None:
        """tau, dq: (n, 12) applied torque [N·m] and joint speed after the substep [rad/s];
        unclamped (n,): each robot's fastest joint before the engine's clamp (None: dq's)."""
        a = self.acc
        speed = np.abs(dq)
        fastest = speed.max(axis=1)
        np.maximum(a[:, COL["joint_speed"]], fastest, out=a[:, COL["joint_speed"]])
        raw = fastest if unclamped is None else unclamped
        np.maximum(a[:, COL["joint_speed_unclamped"]], raw, out=a[:, COL["joint_speed_unclamped"]])
        at = fastest >= (1.0 - 1e-6) * self.motors.joint_speed_clamp
        a[:, COL["at_clamp"]] = np.maximum(a[:, COL["at_clamp"]], at)
        ratio = (speed / self.vlim).max(axis=1)
        np.maximum(a[:, COL["joint_speed_ratio"]], ratio, out=a[:, COL["joint_speed_ratio"]])
        joint_power = tau * dq
        power = np.maximum(joint_power, 0.0).sum(axis=1)
        a[:, COL["pos_work"]] += power * self.dt
        off = np.maximum(joint_power - self.motors.power_envelope(dq), 0.0).sum(axis=1)
        a[:, COL["off_curve_work"]] += off * self.dt
        np.maximum(a[:, COL["peak_power"]], power, out=a[:, COL["peak_power"]])

    def finish(self, worlds, out: np.ndarray) -> None:
        """Read pose, energy and contacts from each (World, slice); write all into out (n, F)."""
        for w, sl in worlds:
            w.read_sanity(self.acc[sl])
        out[:] = self.acc


# --- figures from traces (pure) -----------------------------------------------------------
def real_speed(xy: np.ndarray, valid: np.ndarray, dt: float, settle_s: float = SETTLE_S) -> np.ndarray:
    """(n,) ground the trunk covers over time [m/s], each robot from settle_s to its last valid step.

    The path length, Σ |xy[t] - xy[t-1]| over policy steps, not the chord: a robot running a
    circle covers its speed in ground but little straight-line distance (dash/flat/hybrid seed
    3 circled at ~6 m/s with a 2 m/s chord). Gait sway adds to the path, but little: 8 cm/s of
    sideways sway on 1 m/s of travel adds 0.3%.

    Args:
        xy: (T, n, 2) trunk position [m]; valid: (T, n) bool, the first episode.
    Robots whose episode ends within settle_s + 0.5 s get NaN.
    """
    return _speed(xy, valid, dt, settle_s, chord=False)


def net_speed(xy: np.ndarray, valid: np.ndarray, dt: float, settle_s: float = SETTLE_S) -> np.ndarray:
    """(n,) straight-line distance from settle_s to the last valid step over the time [m/s]."""
    return _speed(xy, valid, dt, settle_s, chord=True)


def _speed(xy: np.ndarray, valid: np.ndarray, dt: float, settle_s: float, chord: bool) -> np.ndarray:
    start = int(round(settle_s / dt))
    T, n = valid.shape
    out = np.full(n, np.nan)
    for i in range(n):
        last = int(np.flatnonzero(valid[:, i])[-1]) if valid[:, i].any() else -1
        if last - start >= int(round(0.5 / dt)):
            seg = xy[start : last + 1, i]
            dist = (np.linalg.norm(seg[-1] - seg[0]) if chord
                    else np.linalg.norm(np.diff(seg, axis=0), axis=1).sum())
            out[i] = dist / ((last - start) * dt)
    return out


def energy_excess(energy: np.ndarray, work: np.ndarray, valid: np.ndarray, window: int) -> np.ndarray:
    """Excess of mechanical-energy gain over motor positive work in each window [J].

    Args:
        energy: (T, n) mechanical energy after each step [J]; work: (T, n) positive motor
            work during each step [J]; valid: (T, n) bool; window: steps per window.
    Returns: (num_windows,) ΔE - W over every complete window of every robot's first
    episode (windows start at step 0 and do not overlap).
    """
    out = []
    T, n = energy.shape
    for i in range(n):
        m = int(valid[:, i].sum())  # the first episode is a prefix
        for a in range(0, m - window, window):
            b = a + window
            gain = energy[b, i] - energy[a, i]  # from the end of step a to the end of step b
            out.append(gain - work[a + 1 : b + 1, i].sum())
    return np.asarray(out)


def summarize(trace: np.ndarray, valid: np.ndarray, dt: float, peak_power_w: float,
              velocity_limit: np.ndarray) -> dict:
    """metrics.json figures from the sanity trace (T, n, len(FIELDS)) of an evaluation."""
    v = valid
    col = lambda name: trace[..., COL[name]]  # noqa: E731 - a local accessor
    xy = trace[..., [COL["x"], COL["y"]]]
    speeds = real_speed(xy, v, dt)
    excess = energy_excess(col("energy"), col("pos_work"), v, int(round(WINDOW_S / dt)))
    stance = col("stance")[v].sum()
    contacts = col("contacts")[v].sum()
    pos_power = col("pos_work")[v] / dt
    fin = np.isfinite(speeds)
    net = net_speed(xy, v, dt)
    out = {
        "real_speed_m_s": float(np.mean(speeds[fin])) if fin.any() else float("nan"),
        "real_speed_max_m_s": float(np.max(speeds[fin])) if fin.any() else float("nan"),
        "net_speed_m_s": float(np.mean(net[fin])) if fin.any() else float("nan"),  # chord: turning shows as a gap
        "joint_speed_p99_rad_s": float(np.percentile(col("joint_speed")[v], 99)),
        "joint_speed_limit_rad_s": [float(x) for x in np.asarray(velocity_limit)[:3]],
        "joint_speed_ratio_p99": float(np.percentile(col("joint_speed_ratio")[v], 99)),
        "joint_speed_unclamped_p99_rad_s": float(np.percentile(col("joint_speed_unclamped")[v], 99)),
        "joint_speed_at_clamp_share": float(col("at_clamp")[v].mean()),  # steps with a joint held by the clamp
        "motor_power_peak_w": float(col("peak_power")[v].max()),
        "motor_power_peak_ratio": float(col("peak_power")[v].max() / peak_power_w),
        "motor_power_mean_w": float(pos_power.mean()),
        "motor_power_limit_w": float(peak_power_w),
        # share of the motors' positive work done beyond their curve (time discretisation)
        "motor_work_off_curve_share": float(col("off_curve_work")[v].sum() / col("pos_work")[v].sum())
        if col("pos_work")[v].sum() > 0 else 0.0,
        "penetration_p99_m": float(np.percentile(col("penetration")[v], 99)),
        "penetration_max_m": float(col("penetration")[v].max()),
        "foot_slip_m_s": float(col("slip_sum")[v].sum() / stance) if stance else 0.0,
        "nontoe_contact_share": float(col("nontoe")[v].sum() / contacts) if contacts else 0.0,
        "energy_excess_max_j": float(excess.max()) if excess.size else 0.0,
        "energy_excess_window_share": float((excess > ENERGY_TOL_J).mean()) if excess.size else 0.0,
        "energy_tolerance_j": ENERGY_TOL_J,
    }
    out["sanity_violations"] = violations(out)
    return out


def violations(metrics: dict) -> list[str]:
    """Names of the BOUNDS a metrics dict breaks (a missing figure breaks nothing)."""
    return [k for k, bound in BOUNDS.items() if k in metrics and metrics[k] is not None
            and np.isfinite(metrics[k]) and metrics[k] > bound]
