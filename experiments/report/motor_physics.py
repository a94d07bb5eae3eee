"""What the A1's motors as physics changed (plan.MOTOR_PHYSICS: trained on MuJoCo under
actuator=a1_dc_motor, seed 1, evaluated in MuJoCo and in PyBullet): beside the tables' cell
(PyBullet, a1_motor, seed 1), the dash speed, the fastest joint, w_tau, the proposed/hybrid
dash ratio and the sanity bounds each new cell breaks."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from a1_softmix.config import run_name
from experiments import plan

from .runs import checkpoint_iteration, read_json, sanity_of
from .text import fmt, md_table

ENGINE, ACTUATOR = "mujoco", "a1_dc_motor"
MOTOR_INTRO = ("Three cells trained again, seed 1, on MuJoCo under `actuator=a1_dc_motor` (the a1_motor curve with"
               " braking past the no-load speed, held within each substep, rotor inertia 0.01 kg·m², no joint clamp"
               " below 100 rad/s; docs/engines.md), evaluated on the protocol in MuJoCo and in PyBullet (its rotor"
               " links), beside the tables' cell (PyBullet, a1_motor, seed 1). The fastest joint is the speed the"
               " engine integrated before any clamp (PyBullet: the clamped speed).")
# (column, metrics.json key, digits)
FIGURES = (("return", "mean_return", 2), ("real speed [m/s]", "real_speed_m_s", 2),
           ("fastest joint p99 [rad/s]", "joint_speed_unclamped_p99_rad_s", 1), ("w_tau", "mean_w_torque", 2))


def _metrics(run: Path, tag: str) -> dict | None:
    return read_json(run / "eval" / tag / "metrics.json")


def motor_physics_rows(runs_root: Path, stash_root: Path | None = None) -> list[dict]:
    """One row per (cell, where): the tables' cell, then the new run in MuJoCo and in PyBullet;
    ``state`` says 'training (iteration N)' where a new run has no evaluation yet (its latest
    checkpoint under runs_root, or its stash under stash_root)."""
    rows = []
    for task, terrain, controller in plan.MOTOR_PHYSICS_CELLS:
        cell = f"{task}/{terrain}/{controller}"
        tables = Path(runs_root) / run_name(task, terrain, controller) / "seed1"
        new = Path(runs_root) / run_name(task, terrain, controller, ENGINE, ACTUATOR) / "seed1"
        done = (new / "summary.json").is_file()
        it = checkpoint_iteration(new) if new.is_dir() else None
        stash = Path(stash_root) / new.parent.name / new.name if stash_root is not None else None
        if it is None and stash is not None and stash.is_dir():
            it = checkpoint_iteration(stash)
        state = "trained" if done else (f"training (iteration {it})" if it is not None else "not started")
        for where, run, tag in (("tables: PyBullet, a1_motor", tables, "none"), ("MuJoCo, a1_dc_motor", new, "none"),
                                ("PyBullet, a1_dc_motor", new, "none_pybullet")):
            m = _metrics(run, tag)
            row = {"cell": cell, "where": where, "state": "evaluated" if m else (state if run == new else "n/a")}
            for _, key, _ in FIGURES:
                row[key] = (m or {}).get(key)
            if m and "joint_speed_unclamped_p99_rad_s" not in m:  # older metrics: the clamped speed
                row["joint_speed_unclamped_p99_rad_s"] = m.get("joint_speed_p99_rad_s")
            row["sanity"] = (", ".join(sanity_of(m)[1]) or "ok") if m else ""
            rows.append(row)
    return rows


def dash_ratio(rows: list[dict], where: str) -> float | None:
    """Table IV's proposed / hybrid return under one physics, where both are evaluated."""
    r = {x["cell"]: x["mean_return"] for x in rows if x["where"] == where and x["mean_return"] is not None}
    p, h = r.get("dash/flat/proposed"), r.get("dash/flat/hybrid")
    return p / h if p is not None and h else None


def motor_physics_markdown(runs_root: Path, stash_root: Path | None = None) -> str:
    """The table and the dash ratios; '' when no new run exists yet."""
    rows = motor_physics_rows(runs_root, stash_root)
    if not any(r["state"] != "not started" for r in rows if r["where"] != "tables: PyBullet, a1_motor"):
        return ""
    body = [[r["cell"], r["where"], r["state"], *[fmt(r[k], d) for _, k, d in FIGURES], r["sanity"]] for r in rows]
    out = md_table(["cell", "physics", "state", *[c for c, _, _ in FIGURES], "sanity bounds broken"], body)
    wheres = dict.fromkeys(r["where"] for r in rows)
    ratios = [f"{w}: {fmt(dash_ratio(rows, w), 2)}" for w in wheres]
    return out + "\nDash proposed / hybrid (Table IV's ratio; the paper: 2.27): " + "; ".join(ratios) + ".\n"
