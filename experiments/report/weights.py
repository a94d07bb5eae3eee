"""Mixing weights from weights.csv: curves over training (figs. 3-4) and final weights (claim 3)."""

from __future__ import annotations

import pandas as pd

# Column of weights.csv holding each figure's weight (see a1_softmix.control.stack).
W_POS, W_TAU = "joint_position", "torque"


def weight_curves(weights: pd.DataFrame, member: str) -> dict[tuple, pd.DataFrame]:
    """One weight over training: DataFrame(env_step, mean, min, max, seeds, finished) per curve.

    Finished seeds of a cell share one curve, keyed (task, terrain, controller): their mean and
    min-max band (figs. 3-4). A seed still training has its own, keyed (task, terrain,
    controller, seed), so a partial run neither shortens a cell's band nor shifts its mean
    where it stops.
    """
    out = {}
    if weights.empty or member not in weights:
        return out
    # A row written twice at one step (a run interrupted mid-iteration, before WeightsCSV
    # dropped such rows on resume) counts once: the last one, from the redone iteration.
    w = weights.dropna(subset=[member]).drop_duplicates(
        ["task", "terrain", "controller", "seed", "env_step"], keep="last")
    cell = ["task", "terrain", "controller"]
    parts = [(tuple(k), g) for k, g in w[w["finished"]].groupby(cell, sort=True)]
    parts += [(tuple(k), g) for k, g in w[~w["finished"]].groupby([*cell, "seed"], sort=True)]
    for key, g in sorted(parts, key=lambda kg: tuple(str(x) for x in kg[0])):
        agg = g.groupby("env_step")[member].agg(["mean", "min", "max", "count"]).reset_index()
        out[key] = agg.rename(columns={"count": "seeds"}).assign(finished=bool(g["finished"].all()))
    return out


def final_weights(weights: pd.DataFrame) -> pd.DataFrame:
    """Per finished run (task, terrain, controller, seed): mean of each weight over the last 10%
    of weights.csv rows (as train.summarize does), plus the last env_step."""
    if weights.empty or not weights["finished"].any():
        return pd.DataFrame()
    keys = ("env_step", "task", "terrain", "controller", "seed", "finished")
    members = [c for c in weights.columns if c not in keys]
    rows = []
    for key, g in weights[weights["finished"]].groupby(["task", "terrain", "controller", "seed"], sort=True):
        g = g.sort_values("env_step")
        tail = g.tail(max(1, len(g) // 10))
        row = dict(zip(("task", "terrain", "controller", "seed"), key))
        row["last_env_step"] = int(g["env_step"].iloc[-1])
        for m in members:
            row[m] = float(tail[m].mean()) if tail[m].notna().any() else float("nan")
        rows.append(row)
    return pd.DataFrame(rows)


def final_weight(fw: pd.DataFrame, task: str, terrain: str, controller: str, member: str) -> float:
    if fw.empty or member not in fw:
        return float("nan")
    m = fw[(fw.task == task) & (fw.terrain == terrain) & (fw.controller == controller)][member].dropna()
    return float(m.mean()) if len(m) else float("nan")
