"""The sim-to-sim check: every policy and the MPC evaluated again in MuJoCo on the same
protocol (eval/<tag>_mujoco beside eval/<tag>, docs/engines.md), set beside PyBullet.

``engine_view`` turns the MuJoCo evaluations into a metrics frame shaped like PyBullet's
(protocol ``none_mujoco`` read as ``none``), so the claims are computed on it with the same
functions as the paper tables' (claims.py)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from a1_softmix.config import controller_trainable

from . import claims as C
from .runs import seed_values
from .summary import short_verdict, verdict_word
from .text import fmt, md_table

ENGINE = "mujoco"
# the cells of the tables and of the extra rows, with their protocols (ablations)
PROTOCOLS = ("none", "no_torque")
# (column, metrics.json key, digits): PyBullet's fastest joint is its clamped speed (it clamps
# inside its step), MuJoCo's is the speed it integrated before its emulated clamp
FIGURES = (("return", "mean_return", 2), ("falls", "fall_rate", 2), ("real speed [m/s]", "real_speed_m_s", 2))


def engine_view(metrics: pd.DataFrame, engine: str = ENGINE) -> pd.DataFrame:
    """The evaluations run on ``engine`` (protocol '<p>_<engine>'), with their protocol read as
    '<p>': a metrics frame the table and claim functions take as they take PyBullet's."""
    if metrics.empty or "protocol" not in metrics:
        return metrics.iloc[0:0]
    suffix = f"_{engine}"
    m = metrics[metrics.protocol.str.endswith(suffix)].copy()
    m["protocol"] = m.protocol.str[: -len(suffix)]
    return m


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
