"""The sim-to-sim check: every policy and the MPC evaluated again in MuJoCo on the same
protocol (eval/<tag>_mujoco beside eval/<tag>, docs/engines.md), set beside PyBullet; and the
other way round, cells trained on MuJoCo under the tables' actuator (<cell>_mujoco) evaluated in
both engines, beside the same cell trained on PyBullet.

``engine_view`` turns the MuJoCo evaluations into a metrics frame shaped like PyBullet's
(protocol ``none_mujoco`` read as ``none``), so the claims are computed on it with the same
functions as the paper tables' (claims.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from a1_softmix.config import controller_trainable, run_name

from . import claims as C
from .runs import engine_view as runs_engine_view
from .runs import parse_run_name, read_json, sanity_of, seed_values
from .summary import short_verdict, verdict_word
from .text import fmt, md_table, short_commit

ENGINE = "mujoco"
# the cells of the tables and of the extra rows, with their protocols (ablations)
PROTOCOLS = ("none", "no_torque")
# (column, metrics.json key, digits): PyBullet's fastest joint is its clamped speed (it clamps
# inside its step), MuJoCo's is the speed it integrated before its emulated clamp
FIGURES = (("return", "mean_return", 2), ("falls", "fall_rate", 2), ("real speed [m/s]", "real_speed_m_s", 2))


def engine_view(metrics: pd.DataFrame, engine: str = ENGINE) -> pd.DataFrame:
    """The tables' evaluations run on ``engine`` (protocol '<p>_<engine>'), read as '<p>'
    (runs.engine_view)."""
    return runs_engine_view(metrics, engine)


def _cells(metrics: pd.DataFrame) -> list[tuple[str, str, str, str]]:
    """(task, terrain, controller, protocol) of every cell evaluated in both engines."""
    mj = engine_view(metrics)
    if mj.empty:
        return []
    both = mj.merge(metrics[metrics.protocol.isin(PROTOCOLS)], on=["task", "terrain", "controller", "protocol"])
    keys = both[["task", "terrain", "controller", "protocol"]].drop_duplicates()
    order = {"velocity": 0, "dash": 1}
    return sorted(map(tuple, keys.to_numpy()), key=lambda k: (order.get(k[0], 9), k[1], k[2], k[3]))


def _mean(values: pd.Series) -> float:
    return float(values.mean()) if len(values) else float("nan")


def sim_to_sim_rows(metrics: pd.DataFrame) -> list[dict]:
    """One dict per cell: seeds, and each FIGURES key's mean over seeds in both engines, the
    fastest joint p99 in both (before any clamp in MuJoCo), and MuJoCo / PyBullet returns."""
    mj = engine_view(metrics)
    rows = []
    for task, terrain, controller, protocol in _cells(metrics):
        row = {"task": task, "terrain": terrain, "controller": controller, "protocol": protocol}
        seeds = None
        for _, key, _ in FIGURES:
            pb = seed_values(metrics, task, terrain, controller, key, protocol)
            mu = seed_values(mj, task, terrain, controller, key, protocol)
            common = pb.index.intersection(mu.index)  # the same seeds in both engines
            seeds = common if seeds is None else seeds
            row[f"{key}_pybullet"], row[f"{key}_mujoco"] = _mean(pb[common]), _mean(mu[common])
        pb_joint = seed_values(metrics, task, terrain, controller, "joint_speed_p99_rad_s", protocol)
        mu_joint = seed_values(mj, task, terrain, controller, "joint_speed_unclamped_p99_rad_s", protocol)
        row["joint_pybullet"] = _mean(pb_joint.reindex(seeds).dropna())
        row["joint_mujoco"] = _mean(mu_joint.reindex(seeds).dropna())
        row["seeds"] = list(map(int, seeds))
        pb_r, mu_r = row["mean_return_pybullet"], row["mean_return_mujoco"]
        row["return_ratio"] = mu_r / pb_r if pb_r and np.isfinite(pb_r) else float("nan")
        rows.append(row)
    return rows


def sim_to_sim_markdown(metrics: pd.DataFrame) -> str:
    """The sim-to-sim table: per cell, PyBullet → MuJoCo for return, falls, real speed and the
    fastest joint, and MuJoCo's return over PyBullet's; '' when nothing ran in MuJoCo."""
    rows = sim_to_sim_rows(metrics)
    if not rows:
        return ""
    body = []
    for r in rows:
        label = f"{r['task']}/{r['terrain']}/{r['controller']}" + ("" if r["protocol"] == "none" else f", {r['protocol']}")
        n = len(r["seeds"])
        unit = "seed" if controller_trainable(r["controller"]) else "eval seed"
        cells = [f"{fmt(r[f'{k}_pybullet'], d)} → {fmt(r[f'{k}_mujoco'], d)}" for _, k, d in FIGURES]
        body.append([label, f"{n} {unit}{'s' if n != 1 else ''}", *cells,
                     f"{fmt(r['joint_pybullet'], 1)} → {fmt(r['joint_mujoco'], 1)}", fmt(r["return_ratio"], 2)])
    return md_table(["cell", "seeds", *[c for c, _, _ in FIGURES], "fastest joint p99 [rad/s]", "return MuJoCo/PyBullet"],
                    body)


def claims_in_mujoco(metrics: pd.DataFrame) -> list[tuple[int, str, str]]:
    """(number, title, verdict in MuJoCo) of the claims that rest on evaluations (1, 2, 5),
    computed by claims.py on the MuJoCo evaluations."""
    mj = engine_view(metrics)
    if mj.empty:
        return []
    return [(1, C.CLAIM_TITLES[0], C.claim_mpc_best(mj)[0]),
            (2, C.CLAIM_TITLES[1], C.claim_proposed_beats_hybrid(mj)[0]),
            (5, C.CLAIM_TITLES[4], C.claim_no_torque(mj)[0])]


def claims_engines_markdown(claims: list[tuple], metrics: pd.DataFrame) -> str:
    """Which verdicts hold in both engines and which change: a table of the claims that rest
    on evaluations, their PyBullet verdict (the paper tables') and their MuJoCo one."""
    mj = claims_in_mujoco(metrics)
    if not mj:
        return ""
    pb = {num: verdict for num, _, verdict, *_ in claims}
    rows = []
    for num, title, v in mj:
        a, b = short_verdict(pb.get(num, "not measured")), short_verdict(v)
        same = "n/a" if "not measured" in (verdict_word(a), verdict_word(b)) else (
            "holds" if verdict_word(a) == verdict_word(b) else "changes")
        rows.append([f"({num}) {title}", a, b, same])
    return md_table(["claim", "PyBullet", "MuJoCo", "in both engines"], rows)


def trained_in_mujoco_rows(runs_root: Path, metrics: pd.DataFrame) -> list[dict]:
    """One dict per cell trained on MuJoCo under the tables' actuator (runs_root/<cell>_mujoco,
    config.run_name), over its seeds evaluated in both engines: each FIGURES key's mean in MuJoCo
    (eval/none) and in PyBullet (eval/none_pybullet), PyBullet's return over MuJoCo's, the
    commits; and the same cell trained on PyBullet (``metrics``: its PyBullet return over seeds)."""
    rows = []
    for d in sorted(Path(runs_root).glob(f"*_{ENGINE}")):
        key = parse_run_name(d.name[: -len(ENGINE) - 1])
        if key is None or d.name != run_name(*key, engine=ENGINE):
            continue
        seeds, ev, trained = [], {"mujoco": [], "pybullet": []}, set()
        for s in sorted(d.glob("seed*")):
            mu, pb = (read_json(s / "eval" / tag / "metrics.json") for tag in ("none", "none_pybullet"))
            if mu is not None and pb is not None and s.name[4:].isdigit():
                seeds.append(int(s.name[4:]))
                ev["mujoco"].append(mu)
                ev["pybullet"].append(pb)
                summary = read_json(s / "summary.json") or {}
                trained.update(summary.get("commits_all_sessions") or [summary.get("commit") or ""])
        if not seeds:
            continue
        row = {"task": key[0], "terrain": key[1], "controller": key[2], "seeds": seeds,
               "train_commits": sorted(short_commit(c) for c in trained),
               "commits": sorted({short_commit(m.get("commit") or "") for e in ev.values() for m in e})}
        for _, k, _ in FIGURES:
            for where, ms in ev.items():
                row[f"{k}_{where}"] = _mean(pd.Series([m.get(k) for m in ms], dtype=float).dropna())
        for where, ms in ev.items():  # every bound any seed's evaluation breaks (report/runs.sanity_of)
            row[f"sanity_{where}"] = list(dict.fromkeys(b for m in ms for b in sanity_of(m)[1]))
        mu_r, pb_r = row["mean_return_mujoco"], row["mean_return_pybullet"]
        row["return_ratio"] = pb_r / mu_r if mu_r and np.isfinite(mu_r) else float("nan")
        tables = seed_values(metrics, *key, "mean_return") if not metrics.empty else pd.Series(dtype=float)
        row["tables_return"], row["tables_seeds"] = _mean(tables), len(tables)
        rows.append(row)
    return rows


def trained_in_mujoco_markdown(rows: list[dict]) -> str:
    """The other-way-round table: per cell trained on MuJoCo, MuJoCo → PyBullet for return, falls
    and real speed, PyBullet's return over MuJoCo's, and the cell trained on PyBullet; '' if none."""
    if not rows:
        return ""
    body = []
    for r in rows:
        n, k = len(r["seeds"]), r["tables_seeds"]
        cells = [f"{fmt(r[f'{key}_mujoco'], d)} → {fmt(r[f'{key}_pybullet'], d)}" for _, key, d in FIGURES]
        body.append([f"{r['task']}/{r['terrain']}/{r['controller']}", f"{n} seed{'s' if n != 1 else ''}", *cells,
                     fmt(r["return_ratio"], 2), f"{fmt(r['tables_return'], 2)} ({k} seed{'s' if k != 1 else ''})",
                     " → ".join(", ".join(r[f"sanity_{w}"]) or "none" for w in ("mujoco", "pybullet")),
                     ", ".join(r["train_commits"]), ", ".join(r["commits"])])
    return md_table(["cell trained on MuJoCo", "seeds", *[c for c, _, _ in FIGURES], "return PyBullet/MuJoCo",
                     "return trained on PyBullet", "sanity bounds broken", "training commits", "evaluation commits"],
                    body)
