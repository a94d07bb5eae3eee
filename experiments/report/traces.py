"""Evaluation traces (traces.csv): time step, flight phases, weight in contact vs in flight."""

from __future__ import annotations

import numpy as np
import pandas as pd

from a1_softmix.metrics import flight_steps

from .runs import LEGS

# The trace columns the report reads (claim 4, figs. 5-6): what results/ keeps of a trace.
COLUMNS = ("robot", "step", "t_s", "w_torque", *(f"contact_{leg}" for leg in LEGS), "vx")


def trace_dt(tr: pd.DataFrame) -> float:
    """Policy step [s] from the trace's t_s column (0.02 s if it cannot be told)."""
    d = tr.sort_values(["robot", "step"]).groupby("robot")["t_s"].diff().dropna()
    return float(d.median()) if len(d) else 0.02


def air_times_from_traces(tr: pd.DataFrame) -> pd.DataFrame:
    """Flight phases that end in a touchdown, per robot and leg: DataFrame(robot, leg, air_s).

    A flight is a run of steps with contact 0 after a contact and before the next contact
    (the definition of a1_softmix.metrics.air_times)."""
    dt = trace_dt(tr)
    rows = []
    for robot, g in tr.sort_values(["robot", "step"]).groupby("robot"):
        for leg in LEGS:
            col = f"contact_{leg}"
            if col not in g:
                continue
            rows += [(robot, leg, n * dt) for n in flight_steps(g[col].to_numpy() > 0)]
    return pd.DataFrame(rows, columns=["robot", "leg", "air_s"])


def contact_vs_flight(tr: pd.DataFrame, weight: str = "w_torque") -> dict:
    """Mean of a weight over (step, leg) pairs with the foot in contact vs in flight.

    Each trace row counts once per leg; also the per-robot comparison (how many robots
    have a higher contact mean than flight mean)."""
    contact = np.stack([tr[f"contact_{leg}"].to_numpy() > 0 for leg in LEGS], axis=1)  # (rows, 4)
    w = np.repeat(tr[weight].to_numpy(float)[:, None], 4, axis=1)
    out = {
        "mean_contact": float(w[contact].mean()) if contact.any() else float("nan"),
        "mean_flight": float(w[~contact].mean()) if (~contact).any() else float("nan"),
        "n_contact": int(contact.sum()),
        "n_flight": int((~contact).sum()),
    }
    higher = total = 0
    robots = tr["robot"].to_numpy()
    for r in np.unique(robots):
        m = robots == r
        c, ww = contact[m], w[m]
        if c.any() and (~c).any():
            total += 1
            higher += int(ww[c].mean() > ww[~c].mean())
    out["robots_contact_higher"], out["robots_compared"] = higher, total
    feet = contact.sum(axis=1)
    w1 = w[:, 0]
    out["corr_feet_down"] = (float(np.corrcoef(w1, feet)[0, 1])
                             if len(w1) > 1 and w1.std() > 0 and feet.std() > 0 else float("nan"))
    out["mean_all_feet_up"] = float(w1[feet == 0].mean()) if (feet == 0).any() else float("nan")
    out["mean_some_foot_down"] = float(w1[feet > 0].mean()) if (feet > 0).any() else float("nan")
    return out


def pick_agent(tr: pd.DataFrame) -> int:
    """The robot with the longest episode in the trace (lowest id on ties)."""
    length = tr.groupby("robot")["t_s"].max()
    return int(length[length == length.max()].index.min())


def speed_over_time(tr: pd.DataFrame) -> pd.DataFrame:
    """Per time step: mean and std of body vx over the robots still in their episode."""
    return tr.groupby("t_s")["vx"].agg(["mean", "std", "count"]).reset_index()


def speed_over_seeds(traces: dict[int, pd.DataFrame]) -> pd.DataFrame:
    """Per time step t_s: over the seeds (each one's vx mean over its robots still in their
    episode), their mean, min, max and count ``seeds``; a seed with no robot left at t_s
    does not count there."""
    per_seed = pd.concat({s: speed_over_time(tr).set_index("t_s")["mean"] for s, tr in traces.items()}, axis=1)
    return pd.DataFrame({"mean": per_seed.mean(axis=1), "min": per_seed.min(axis=1),
                         "max": per_seed.max(axis=1), "seeds": per_seed.count(axis=1)}).reset_index()
