"""What the A1's motors as physics changed (plan.MOTOR_PHYSICS: trained on MuJoCo under
actuator=a1_dc_motor, seed 1, evaluated in MuJoCo and in PyBullet): beside the tables' cell
(PyBullet, a1_motor, seed 1), the dash speed, the fastest joint, w_tau, the proposed/hybrid
dash ratio and the sanity bounds each new cell breaks."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from a1_softmix.config import run_name
from experiments import plan

from .commands import training_command
from .runs import checkpoint_iteration, read_json, sanity_of
from .text import fmt, md_table, short_commit

SETTING = "motor_physics"  # experiments/plan.py SETTINGS: this page's runs are named by its physics
MOTOR_INTRO = (f"The seed-1 run of each of these {len(plan.MOTOR_PHYSICS_CELLS)} cells, trained again on MuJoCo"
               " under `actuator=a1_dc_motor` (the a1_motor curve with braking past the no-load speed, held within each substep, rotor inertia 0.01 kg·m², no joint clamp"
               " below 100 rad/s; docs/engines.md), evaluated on the protocol in MuJoCo and in PyBullet (its rotor"
               " links), beside the tables' cell (PyBullet, a1_motor, seed 1); every seed of every cell: Tables"
               " III-IV's evidence sets (b) and (c) in README.md, each run's commands in runs.md. The fastest joint is"
               " the speed the engine integrated before any clamp (PyBullet: the clamped speed). Evaluated on the protocol (64"
               " robots × 20 s, eval seed 12345) with `python -m a1_softmix.evaluate +task=<task> terrain=flat"
               " controller=<c> seed=1 env.sim.engine=mujoco actuator=a1_dc_motor` (eval/none) and the same with"
               " `env.sim.engine=pybullet eval.trained_engine=mujoco` (eval/none_pybullet),"
               " at the commits of the table's last column.")
# (column, metrics.json key, digits)
FIGURES = (("return", "mean_return", 2), ("real speed [m/s]", "real_speed_m_s", 2),
           ("fastest joint p99 [rad/s]", "joint_speed_unclamped_p99_rad_s", 1),
           ("work off the curve", "motor_work_off_curve_share", 3), ("w_tau", "mean_w_torque", 2))
TABLES, NEW = "tables: PyBullet, a1_motor", ("MuJoCo, a1_dc_motor", "PyBullet, a1_dc_motor")
# What is left to test where the dash still runs past the speed bound under the motor physics:
# each a fidelity change with its source, and what one test of it costs on this machine.
CANDIDATES = (
    "What is left where the dash still runs past 4 m/s, each testable by one dash/flat/proposed training on"
    " MuJoCo (about an hour of the machine) and its two evaluations (minutes):"
    " (a) the ground's friction: the paper's 10.0 makes μ = 5 at the toe in both engines, where rubber on"
    " ground is about 0.6-1 (MuJoCo Menagerie's unitree_a1 gives its feet 0.8); it is the paper's stated"
    " terrain, so only a cell beyond the paper could test it, never the tables;"
    " (b) joint friction: Menagerie's A1 has 0.2 N·m of frictionloss per joint, the URDF none (an actuator"
    " option: MuJoCo's frictionloss, PyBullet's velocity motor at zero target with that force);"
    " (c) a supply limit of the battery and drivers on the twelve motors' summed power: no source at hand"
    " gives the A1's, so it needs a measured figure before it can be a model;"
    " (d) the contact model, where the engines differ most visibly on these policies: {gap}.")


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
        new = Path(runs_root) / plan.SETTINGS[SETTING].run_name(task, terrain, controller) / "seed1"
        done = (new / "summary.json").is_file()
        it = checkpoint_iteration(new) if new.is_dir() else None
        stash = Path(stash_root) / new.parent.name / new.name if stash_root is not None else None
        if it is None and stash is not None and stash.is_dir():
            it = checkpoint_iteration(stash)
        state = "trained" if done else (f"training (iteration {it})" if it is not None else "not started")
        for where, run, tag in ((TABLES, tables, "none"), (NEW[0], new, "none"), (NEW[1], new, "none_pybullet")):
            m = _metrics(run, tag)
            row = {"cell": cell, "where": where, "state": "evaluated" if m else (state if run == new else "n/a")}
            for _, key, _ in FIGURES:
                row[key] = (m or {}).get(key)
            if m and "joint_speed_unclamped_p99_rad_s" not in m:  # older metrics: the clamped speed
                row["joint_speed_unclamped_p99_rad_s"] = m.get("joint_speed_p99_rad_s")
            row["sanity"] = (", ".join(sanity_of(m)[1]) or "ok") if m else ""
            row["commit"] = short_commit(m["commit"]) if m and m.get("commit") else "n/a"
            summary = read_json(run / "summary.json") or {}
            row["trained"] = f"`{training_command(summary)}`" if run == new and summary.get("command") else ""
            row["trained_at"] = ", ".join(short_commit(c) for c in summary.get("commits_all_sessions") or [])
            rows.append(row)
    return rows


def dash_ratio(rows: list[dict], where: str) -> float | None:
    """Table IV's proposed / hybrid return under one physics, where both are evaluated."""
    r = {x["cell"]: x["mean_return"] for x in rows if x["where"] == where and x["mean_return"] is not None}
    p, h = r.get("dash/flat/proposed"), r.get("dash/flat/hybrid")
    return p / h if p is not None and h else None


def _value(rows: list[dict], cell: str, where: str, key: str):
    return next((r[key] for r in rows if r["cell"] == cell and r["where"] == where), None)


def changes_markdown(rows: list[dict]) -> str:
    """What the motor physics changed, from the rows: the dash speed, its fastest joint and its
    work off the curve, w_tau, Table IV's ratio, the sanity of each new cell, and, while the
    dash still runs past the speed bound, what is left to test. '' before any new evaluation."""
    from a1_softmix.sanity import BOUNDS

    dash = "dash/flat/proposed"
    v = {w: {k: _value(rows, dash, w, k) for _, k, _ in FIGURES} for w in (TABLES, *NEW)}
    if all(v[w]["real_speed_m_s"] is None for w in NEW):
        return ""
    hyb = {w: _value(rows, "dash/flat/hybrid", w, "real_speed_m_s") for w in NEW}
    out = ["What the motor physics changed (seed 1; MuJoCo / PyBullet beside the tables' a1_motor cell):"]
    out.append(f"- dash speed: dash/flat/proposed runs {fmt(v[NEW[0]]['real_speed_m_s'], 2)} / "
               f"{fmt(v[NEW[1]]['real_speed_m_s'], 2)} m/s (hybrid {fmt(hyb[NEW[0]], 2)} / {fmt(hyb[NEW[1]], 2)}),"
               f" against {fmt(v[TABLES]['real_speed_m_s'], 2)} under a1_motor and the {BOUNDS['real_speed_m_s']:g} m/s bound;")
    out.append(f"- fastest joint: {fmt(v[NEW[0]]['joint_speed_unclamped_p99_rad_s'], 1)} / "
               f"{fmt(v[NEW[1]]['joint_speed_unclamped_p99_rad_s'], 1)} rad/s p99, past the 21 rad/s no-load speed"
               f" with {fmt(v[NEW[0]]['motor_work_off_curve_share'], 3)} / {fmt(v[NEW[1]]['motor_work_off_curve_share'], 3)}"
               f" of the motor work off the curve (a1_motor: {fmt(v[TABLES]['motor_work_off_curve_share'], 3)}). Past the"
               " no-load speed the curve only brakes, so the rest of the body, not the motor, drives a joint there;")
    out.append(f"- w_tau: {fmt(v[TABLES]['mean_w_torque'], 2)} → {fmt(v[NEW[0]]['mean_w_torque'], 2)} / "
               f"{fmt(v[NEW[1]]['mean_w_torque'], 2)};")
    out.append("- Table IV's proposed / hybrid ratio: " + " → ".join(fmt(dash_ratio(rows, w), 2) for w in (TABLES, NEW[0]))
               + f" / {fmt(dash_ratio(rows, NEW[1]), 2)} (the paper: 2.27);")
    sanity = [f"{r['cell']} in {r['where'].split(',')[0]}: {r['sanity']}" for r in rows
              if r["where"] in NEW and r["sanity"]]
    out.append("- sanity bounds of the new cells: " + "; ".join(sanity) + ".")
    speeds = [x for x in (v[NEW[0]]["real_speed_m_s"], v[NEW[1]]["real_speed_m_s"]) if x is not None]
    text = "\n".join(out) + "\n"
    if speeds and max(speeds) > BOUNDS["real_speed_m_s"]:
        pairs = ((v[NEW[0]]["real_speed_m_s"], v[NEW[1]]["real_speed_m_s"]), (hyb[NEW[0]], hyb[NEW[1]]))
        gaps = [abs(a - b) for a, b in pairs if None not in (a, b)]
        gap = (f"the same dash policy's speed differs by {fmt(min(gaps), 1)}-{fmt(max(gaps), 1)} m/s between the engines"
               " (motor_physics.md); a drop and a stance test against a real A1 would say which is right"
               if gaps else "not yet measured")
        text += "\n" + CANDIDATES.format(gap=gap) + "\n"
    return text


def motor_physics_markdown(rows: list[dict], table: bool = True) -> str:
    """The table, the dash ratios and what changed, from motor_physics_rows; '' when no new run
    exists yet. table=False (README.md's section): the table only while nothing new is evaluated."""
    if not any(r["state"] != "not started" for r in rows if r["where"] != TABLES):
        return ""
    changes = changes_markdown(rows)
    out = ""
    if table or not changes:
        body = [[r["cell"], r["where"], r["state"], *[fmt(r[k], d) for _, k, d in FIGURES], r["sanity"], r["commit"]]
                for r in rows]
        out = md_table(["cell", "physics", "state", *[c for c, _, _ in FIGURES], "sanity bounds broken",
                        "evaluated at"], body)
        if table:  # how each new run was trained: its command (scale, seed) and every session's commit
            out += "\nTrained (paper scale, seed 1):\n" + "".join(
                f"- {r['cell']}: {r['trained']}, commits {r['trained_at']}\n" for r in rows
                if r["where"] == NEW[0] and r["trained"])
    if table or not changes:  # the changes name the ratios too
        wheres = dict.fromkeys(r["where"] for r in rows)
        ratios = [f"{w}: {fmt(dash_ratio(rows, w), 2)}" for w in wheres]
        out += "\nDash proposed / hybrid (Table IV's ratio; the paper: 2.27): " + "; ".join(ratios) + ".\n"
    return out + ("\n" + changes if changes and out else changes)
