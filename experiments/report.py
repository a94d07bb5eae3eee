"""Turn finished runs into the paper's tables (III, IV), figures (3-6) and a results README.

    python -m experiments.report --runs runs/paper --out results

Inputs (one directory per run under --runs): ``<task>_<terrain>_<controller>/seed<seed>/``
with summary.json and weights.csv from training and ``eval/<tag>/`` (metrics.json,
episodes.csv, traces.csv) from evaluation; ``<tag>`` is ``none`` (plain protocol) or
``no_torque`` (torque path removed). The MPC has eval directories only.

Outputs in --out: table3.csv/.md, table4.csv/.md, fig3_w_pos.png, fig4_w_tau.png,
fig5_dash_torque_weight_contacts.png, fig6_no_torque_ablation.png and README.md.
Missing runs are "not run" in the tables; a figure without data is skipped (and said so).
Every number in README.md is read from the run files.
"""

from __future__ import annotations

import argparse
import json
import os
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

NOT_RUN = "not run"
TASKS = ("velocity", "dash")
TERRAINS = ("flat", "uneven")
LEGS = ("FR", "FL", "RR", "RL")
# The paper's Table III (velocity tracking) and Table IV (dash); units not stated there.
PAPER_T3 = {
    "flat": {"proposed": 55.53, "hybrid": 39.58, "mpc": 64.36},
    "uneven": {"proposed": 44.51, "hybrid": 24.13, "mpc": 62.63},
}
PAPER_T4 = {"flat": {"proposed": 80.9, "hybrid": 35.65}}
T3_CONTROLLERS = ("proposed", "hybrid", "mpc")
# Column of weights.csv holding each figure's weight (see a1_softmix.control.stack).
W_POS, W_TAU = "joint_position", "torque"
# Claim thresholds (stated in the README next to each verdict).
W_TAU_ABOUT_ZERO = 0.1      # velocity policies: final w_tau at most this is "about 0"
W_TAU_NONTRIVIAL = 0.1      # dash policy: final w_tau at least this is "kept"
CONTACT_RATIO_MIN = 1.05    # claim 4: mean w_tau in contact / in flight at least this
DPI, FIGSIZE = 120, (7, 4)
RUN_DIR = re.compile(r"^(velocity|dash)_(flat|uneven)_(.+)$")
SEED_DIR = re.compile(r"^seed(\d+)$")


# --------------------------------------------------------------------------- loading
def parse_run_name(name: str) -> tuple[str, str, str] | None:
    """'velocity_flat_position_only' -> ('velocity', 'flat', 'position_only'); None if not a run."""
    m = RUN_DIR.match(name)
    return (m.group(1), m.group(2), m.group(3)) if m else None


def find_runs(root: Path) -> pd.DataFrame:
    """One row per <task>_<terrain>_<controller>/seed<seed> directory: task, terrain, controller, seed, path."""
    rows = []
    root = Path(root)
    if root.is_dir():
        for d in sorted(root.iterdir()):
            key = parse_run_name(d.name) if d.is_dir() else None
            if key is None:
                continue
            for s in sorted(d.iterdir()):
                m = SEED_DIR.match(s.name)
                if m and s.is_dir():
                    rows.append({"task": key[0], "terrain": key[1], "controller": key[2],
                                 "seed": int(m.group(1)), "path": s})
    return pd.DataFrame(rows, columns=["task", "terrain", "controller", "seed", "path"])


def _read_json(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def load_summaries(root: Path) -> pd.DataFrame:
    """One row per training run with a summary.json (its keys as columns)."""
    rows = []
    for r in find_runs(root).itertuples():
        s = _read_json(r.path / "summary.json")
        if s is not None:
            rows.append({"task": r.task, "terrain": r.terrain, "controller": r.controller,
                         "seed": r.seed, **s})
    return pd.DataFrame(rows)


def load_metrics(root: Path) -> pd.DataFrame:
    """One row per eval/<tag>/metrics.json: task, terrain, controller, seed, tag, path + its keys.

    The run's identity comes from its directory names (the JSON's own task/terrain/controller
    keys are kept as json_task etc.)."""
    rows = []
    for r in find_runs(root).itertuples():
        ev = r.path / "eval"
        if not ev.is_dir():
            continue
        for t in sorted(ev.iterdir()):
            m = _read_json(t / "metrics.json")
            if m is None:
                continue
            m = {(f"json_{k}" if k in ("task", "terrain", "controller") else k): v for k, v in m.items()}
            rows.append({"task": r.task, "terrain": r.terrain, "controller": r.controller,
                         "seed": r.seed, "tag": t.name, "eval_path": t, **m})
    return pd.DataFrame(rows)


def load_weights(root: Path) -> pd.DataFrame:
    """All weights.csv rows, long by run: task, terrain, controller, seed, finished, env_step, <members...>.

    ``finished`` is whether the run has its summary.json (training ended); a run still in
    progress is drawn in the figures but kept out of the final weights and the claims."""
    frames = []
    for r in find_runs(root).itertuples():
        p = r.path / "weights.csv"
        if not p.is_file():
            continue
        try:
            df = pd.read_csv(p)
        except (pd.errors.EmptyDataError, pd.errors.ParserError):
            continue
        if df.empty or "env_step" not in df:
            continue
        frames.append(df.assign(task=r.task, terrain=r.terrain, controller=r.controller, seed=r.seed,
                                finished=(r.path / "summary.json").is_file()))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def load_traces(root: Path, task: str, terrain: str, controller: str, tag: str = "none",
                seed: int | None = None) -> pd.DataFrame | None:
    """traces.csv of one eval (the lowest seed that has it, unless seed is given), with a seed column."""
    runs = find_runs(root)
    runs = runs[(runs.task == task) & (runs.terrain == terrain) & (runs.controller == controller)]
    if seed is not None:
        runs = runs[runs.seed == seed]
    for r in runs.sort_values("seed").itertuples():
        p = r.path / "eval" / tag / "traces.csv"
        if p.is_file():
            try:
                df = pd.read_csv(p)
            except (pd.errors.EmptyDataError, pd.errors.ParserError):
                continue
            if not df.empty:
                return df.assign(seed=r.seed)
    return None


# --------------------------------------------------------------------------- tables
def metric(metrics: pd.DataFrame, task: str, terrain: str, controller: str, key: str,
           tag: str = "none") -> tuple[float, int]:
    """(mean over seeds, number of seeds) of one metrics.json key; (nan, 0) when not run."""
    if metrics.empty or key not in metrics:
        return float("nan"), 0
    m = metrics[(metrics.task == task) & (metrics.terrain == terrain)
                & (metrics.controller == controller) & (metrics.tag == tag)]
    vals = pd.to_numeric(m[key], errors="coerce").dropna()
    return (float(vals.mean()), int(len(vals))) if len(vals) else (float("nan"), 0)


def _ratio(a, b):
    if isinstance(a, str) or isinstance(b, str) or not np.isfinite(a) or not np.isfinite(b) or b == 0:
        return NOT_RUN
    return a / b


def _cells(metrics, task, terrain, controller, keys) -> dict:
    """{key: value or 'not run'} plus the seed count, for one controller's row cells."""
    out = {}
    _, n = metric(metrics, task, terrain, controller, "mean_return")
    for k in keys:
        v, _ = metric(metrics, task, terrain, controller, k)
        out[k] = v if n else NOT_RUN
    out["seeds"] = n
    return out


def make_table3(metrics: pd.DataFrame) -> pd.DataFrame:
    """Velocity tracking, rows flat and uneven (index 'terrain').

    Per controller c in proposed/hybrid/mpc: c_return (ours, mean over seeds), c_return_paper,
    c_fall_rate, c_vx_rmse, c_seeds; then the unit-free ratios proposed/MPC and hybrid/proposed,
    ours and the paper's. Missing runs are 'not run'."""
    rows = []
    for terrain in TERRAINS:
        row = {"terrain": terrain}
        for c in T3_CONTROLLERS:
            cells = _cells(metrics, "velocity", terrain, c, ("mean_return", "fall_rate", "vx_rmse"))
            row[f"{c}_return"] = cells["mean_return"]
            row[f"{c}_return_paper"] = PAPER_T3[terrain][c]
            row[f"{c}_fall_rate"] = cells["fall_rate"]
            row[f"{c}_vx_rmse"] = cells["vx_rmse"]
            row[f"{c}_seeds"] = cells["seeds"]
        p = PAPER_T3[terrain]
        row["proposed_over_mpc"] = _ratio(row["proposed_return"], row["mpc_return"])
        row["proposed_over_mpc_paper"] = p["proposed"] / p["mpc"]
        row["hybrid_over_proposed"] = _ratio(row["hybrid_return"], row["proposed_return"])
        row["hybrid_over_proposed_paper"] = p["hybrid"] / p["proposed"]
        rows.append(row)
    return pd.DataFrame(rows).set_index("terrain")


def make_table4(metrics: pd.DataFrame) -> pd.DataFrame:
    """Dash on flat ground, one row (index 'terrain'): proposed vs hybrid (and position_only
    when it was run): c_return, c_return_paper (proposed, hybrid), c_mean_vx, c_fall_rate,
    c_seeds; proposed_over_hybrid ours and the paper's."""
    controllers = ["proposed", "hybrid"]
    if metric(metrics, "dash", "flat", "position_only", "mean_return")[1]:
        controllers.append("position_only")
    row = {"terrain": "flat"}
    for c in controllers:
        cells = _cells(metrics, "dash", "flat", c, ("mean_return", "mean_vx", "fall_rate"))
        row[f"{c}_return"] = cells["mean_return"]
        if c in PAPER_T4["flat"]:
            row[f"{c}_return_paper"] = PAPER_T4["flat"][c]
        row[f"{c}_mean_vx"] = cells["mean_vx"]
        row[f"{c}_fall_rate"] = cells["fall_rate"]
        row[f"{c}_seeds"] = cells["seeds"]
    row["proposed_over_hybrid"] = _ratio(row["proposed_return"], row["hybrid_return"])
    row["proposed_over_hybrid_paper"] = PAPER_T4["flat"]["proposed"] / PAPER_T4["flat"]["hybrid"]
    return pd.DataFrame([row]).set_index("terrain")


def fmt(v, digits: int = 3) -> str:
    """A table cell: 'not run' stays, floats get `digits` significant-ish decimals."""
    if isinstance(v, str):
        return v
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{v:.{digits}f}" if abs(v) < 1000 else f"{v:.0f}"


def _md(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def table3_markdown(t3: pd.DataFrame) -> str:
    ret = _md(
        ["terrain", "proposed (ours / paper)", "hybrid (ours / paper)", "MPC (ours / paper)",
         "proposed/MPC (ours / paper)", "hybrid/proposed (ours / paper)"],
        [[terrain,
          *[f"{fmt(r[f'{c}_return'], 2)} / {fmt(r[f'{c}_return_paper'], 2)}" for c in T3_CONTROLLERS],
          f"{fmt(r['proposed_over_mpc'])} / {fmt(r['proposed_over_mpc_paper'])}",
          f"{fmt(r['hybrid_over_proposed'])} / {fmt(r['hybrid_over_proposed_paper'])}"]
         for terrain, r in t3.to_dict("index").items()])
    extra = _md(
        ["terrain", *[f"{c} {k}" for c in T3_CONTROLLERS for k in ("fall rate", "vx RMSE [m/s]", "seeds")]],
        [[terrain, *[fmt(r[f"{c}_{k}"]) for c in T3_CONTROLLERS for k in ("fall_rate", "vx_rmse", "seeds")]]
         for terrain, r in t3.to_dict("index").items()])
    return ("Table III, velocity tracking: mean episode return (ours / paper's)\n\n" + ret
            + "\nFall rate (share of episodes ending in a fall) and forward-velocity tracking error\n\n"
            + extra)


def table4_markdown(t4: pd.DataFrame) -> str:
    controllers = [c for c in ("proposed", "hybrid", "position_only") if f"{c}_return" in t4]
    header = ["terrain"]
    for c in controllers:
        header += [f"{c} return (ours / paper)" if f"{c}_return_paper" in t4 else f"{c} return (ours)",
                   f"{c} mean vx [m/s]", f"{c} fall rate", f"{c} seeds"]
    header.append("proposed/hybrid (ours / paper)")
    rows = []
    for terrain, r in t4.to_dict("index").items():
        row = [terrain]
        for c in controllers:
            ret = fmt(r[f"{c}_return"], 2)
            if f"{c}_return_paper" in t4:
                ret += f" / {fmt(r[f'{c}_return_paper'], 2)}"
            row += [ret, fmt(r[f"{c}_mean_vx"]), fmt(r[f"{c}_fall_rate"]), fmt(r[f"{c}_seeds"])]
        row.append(f"{fmt(r['proposed_over_hybrid'])} / {fmt(r['proposed_over_hybrid_paper'])}")
        rows.append(row)
    return "Table IV, dash on flat ground: mean episode return (ours / paper's)\n\n" + _md(header, rows)


def write_table(t: pd.DataFrame, md: str, stem: Path) -> None:
    t.to_csv(stem.with_suffix(".csv"), na_rep="n/a")
    stem.with_suffix(".md").write_text(md)


# --------------------------------------------------------------------------- weights
def run_label(task: str, terrain: str, controller: str) -> str:
    return f"{task} / {terrain} / {controller}"


def weight_curves(weights: pd.DataFrame, member: str) -> dict[tuple, pd.DataFrame]:
    """(task, terrain, controller) -> DataFrame(env_step, mean, std, seeds) of one weight over seeds."""
    out = {}
    if weights.empty or member not in weights:
        return out
    # A row written twice at one step (a run interrupted mid-iteration, before WeightsCSV
    # dropped such rows on resume) counts once: the last one, from the redone iteration.
    w = weights.dropna(subset=[member]).drop_duplicates(
        ["task", "terrain", "controller", "seed", "env_step"], keep="last")
    for key, g in w.groupby(["task", "terrain", "controller"], sort=True):
        agg = g.groupby("env_step")[member].agg(["mean", "std", "count"]).reset_index()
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


def _plot_curves(curves: dict, ylabel: str, title: str, path: Path) -> bool:
    if not curves:
        return False
    fig, ax = plt.subplots(figsize=FIGSIZE)
    for key, c in curves.items():
        n = int(c["seeds"].max())
        progress = "" if c["finished"].iloc[0] else f" (in progress: {int(c['env_step'].max())} steps)"
        line, = ax.plot(c["env_step"], c["mean"], lw=1.4, ls="-" if not progress else "--",
                        label=run_label(*key) + (f" ({n} seeds)" if n > 1 else "") + progress)
        if n > 1:
            sd = c["std"].fillna(0.0)
            ax.fill_between(c["env_step"], c["mean"] - sd, c["mean"] + sd, color=line.get_color(), alpha=0.2)
    ax.set_xlabel("training env steps per robot (policy steps of 0.02 s)")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def plot_w_pos(weights: pd.DataFrame, path: Path) -> bool:
    """Fig. 3: w_pos (joint-position vs IK target weight) over training, every run that has it."""
    return _plot_curves(weight_curves(weights, W_POS),
                        "w_pos [-] (joint-position targets vs IK)",
                        "Fig. 3: joint-position / IK weight during training (mean over robots)", path)


def plot_w_tau(weights: pd.DataFrame, path: Path) -> bool:
    """Fig. 4: w_tau (direct torque vs PD torque weight) over training, proposed policies."""
    curves = {k: v for k, v in weight_curves(weights, W_TAU).items() if k[2] == "proposed"}
    return _plot_curves(curves, "w_tau [-] (direct torque vs PD torque)",
                        "Fig. 4: torque / position weight during training (mean over robots)", path)


# --------------------------------------------------------------------------- traces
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
            run, seen = 0, False
            for x in g[col].to_numpy() > 0:
                if x:
                    if run and seen:
                        rows.append((robot, leg, run * dt))
                    run, seen = 0, True
                else:
                    run += 1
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


def plot_torque_contacts(tr: pd.DataFrame, path: Path, window_s: float = 4.0, robot: int | None = None) -> bool:
    """Fig. 5: one agent's w_torque over time (top) and its feet's contacts as a raster (bottom)."""
    if tr is None or tr.empty or "w_torque" not in tr:
        return False
    robot = pick_agent(tr) if robot is None else robot
    g = tr[tr.robot == robot].sort_values("step")
    t_end = float(g["t_s"].max())
    t0 = 1.0 if t_end >= window_s + 1.0 else float(g["t_s"].min())  # skip the first second (drop)
    g = g[(g.t_s >= t0) & (g.t_s <= t0 + window_s)]
    dt = trace_dt(tr)
    fig, (a1, a2) = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    a1.plot(g["t_s"], g["w_torque"], color="C3", lw=1.4, label="w_tau (direct-torque weight)")
    a1.set_ylabel("w_tau [-]")
    a1.set_ylim(-0.02, 1.02)
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8, loc="upper right")
    a1.set_title(f"Fig. 5: dash, proposed: torque weight and foot contacts (robot {robot}, seed {int(g.seed.iloc[0])})"
                 if "seed" in g else f"Fig. 5: dash, proposed: torque weight and foot contacts (robot {robot})",
                 fontsize=10)
    for i, leg in enumerate(LEGS):
        c = g[f"contact_{leg}"].to_numpy() > 0
        t = g["t_s"].to_numpy()
        spans = [(t[k] - dt, dt) for k in np.flatnonzero(c)]  # sample k covers (t - dt, t]
        a2.broken_barh(spans, (i - 0.4, 0.8), color="0.2", label="foot in contact" if i == 0 else None)
    a2.set_yticks(range(len(LEGS)), [f"{leg}" for leg in LEGS])
    a2.set_ylim(-0.6, len(LEGS) - 0.4)
    a2.invert_yaxis()
    a2.set_ylabel("leg")
    a2.set_xlabel("time in episode [s]")
    a2.legend(fontsize=8, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def speed_over_time(tr: pd.DataFrame) -> pd.DataFrame:
    """Per time step: mean and std of body vx over the robots still in their episode."""
    return tr.groupby("t_s")["vx"].agg(["mean", "std", "count"]).reset_index()


def plot_no_torque(tr_none: pd.DataFrame, tr_abl: pd.DataFrame, path: Path) -> bool:
    """Fig. 6: dash proposed with vs without the torque path: vx over time and air-time histogram."""
    if tr_none is None or tr_abl is None or tr_none.empty or tr_abl.empty:
        return False
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 2]})
    air = {}
    for tr, lab, col in ((tr_none, "with torque (plain)", "C0"), (tr_abl, "torque removed", "C1")):
        s = speed_over_time(tr)
        a1.plot(s["t_s"], s["mean"], color=col, lw=1.3, label=f"{lab}: mean over robots")
        a1.fill_between(s["t_s"], s["mean"] - s["std"].fillna(0), s["mean"] + s["std"].fillna(0),
                        color=col, alpha=0.2, label=f"{lab}: ± std")
        air[lab] = (air_times_from_traces(tr)["air_s"].to_numpy(), col)
    a1.set_xlabel("time in episode [s]")
    a1.set_ylabel("forward body speed vx [m/s]")
    a1.set_title("forward speed (robots still in their episode)", fontsize=10)
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7, loc="best")
    allv = np.concatenate([v for v, _ in air.values()]) if air else np.array([])
    if allv.size:
        bins = np.linspace(0.0, max(float(allv.max()), 0.04) + 1e-9, 25)
        for lab, (v, col) in air.items():
            if v.size:
                a2.hist(v, bins=bins, density=True, histtype="step", lw=1.5, color=col,
                        label=f"{lab}: mean {v.mean():.3f} s (n={v.size})")
    else:
        a2.text(0.5, 0.5, "no complete flight phases", ha="center", va="center", transform=a2.transAxes)
    a2.set_xlabel("foot air time per flight phase [s]")
    a2.set_ylabel("density [1/s]")
    a2.set_title("foot air-time distribution (all legs)", fontsize=10)
    a2.grid(alpha=0.3)
    a2.legend(fontsize=7, loc="best")
    fig.suptitle("Fig. 6: dash, proposed policy with vs without the torque command")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


# --------------------------------------------------------------------------- claims
def _num(v) -> float:
    return float("nan") if isinstance(v, str) else float(v)


def claim_mpc_best(t3: pd.DataFrame) -> tuple[str, str]:
    """(1) MPC has a higher velocity-tracking return than proposed and hybrid on each terrain."""
    parts, verdicts = [], []
    for terrain, r in t3.to_dict("index").items():
        vals = {c: _num(r[f"{c}_return"]) for c in T3_CONTROLLERS}
        pairs = [c for c in ("proposed", "hybrid") if np.isfinite(vals["mpc"]) and np.isfinite(vals[c])]
        verdicts += [vals["mpc"] > vals[c] for c in pairs]
        text = f"{terrain}: return MPC {fmt(r['mpc_return'], 2)} vs " + ", ".join(
            f"{c} {fmt(r[f'{c}_return'], 2)}" for c in ("proposed", "hybrid"))
        text += "; vx RMSE MPC " + fmt(r["mpc_vx_rmse"]) + " m/s vs " + ", ".join(
            f"{c} {fmt(r[f'{c}_vx_rmse'])}" for c in ("proposed", "hybrid"))
        if pairs:
            best = all(vals["mpc"] > vals[c] for c in pairs)
            text += f" (MPC {'highest' if best else 'not highest'} return of those run)"
        else:
            text += " (not measured)"
        parts.append(text)
    return _verdict(verdicts, 2 * len(t3)), "; ".join(parts)


def _verdict(verdicts: list[bool], expected: int) -> str:
    if not verdicts:
        return "not measured"
    if not all(verdicts):
        return "not supported"
    return "supported" if len(verdicts) == expected else "supported (only where measured)"


def claim_proposed_beats_hybrid(t3: pd.DataFrame, t4: pd.DataFrame) -> tuple[str, str]:
    """(2) proposed's return > hybrid's on velocity flat, velocity uneven and dash flat."""
    cases = [(f"velocity {k}", r) for k, r in t3.to_dict("index").items()]
    cases += [(f"dash {k}", r) for k, r in t4.to_dict("index").items()]
    parts, verdicts = [], []
    for name, r in cases:
        p, h = _num(r["proposed_return"]), _num(r["hybrid_return"])
        if np.isfinite(p) and np.isfinite(h):
            verdicts.append(p > h)
            parts.append(f"{name}: proposed {p:.2f} vs hybrid {h:.2f} ({'higher' if p > h else 'not higher'})")
        else:
            parts.append(f"{name}: not measured (proposed {fmt(r['proposed_return'], 2)}, "
                         f"hybrid {fmt(r['hybrid_return'], 2)})")
    return _verdict(verdicts, len(cases)), "; ".join(parts)


def claim_w_tau(fw: pd.DataFrame, metrics: pd.DataFrame) -> tuple[str, str]:
    """(3) velocity policies end training with w_tau about 0; the dash policy keeps it."""
    vel = {t: final_weight(fw, "velocity", t, "proposed", W_TAU) for t in TERRAINS}
    dash = final_weight(fw, "dash", "flat", "proposed", W_TAU)
    ev = {k: metric(metrics, *k, "proposed", "mean_w_torque")[0]
          for k in [("velocity", "flat"), ("velocity", "uneven"), ("dash", "flat")]}
    text = (", ".join(f"velocity {t} {fmt(v)}" for t, v in vel.items()) + f", dash flat {fmt(dash)}"
            + " (training, last 10% of weights.csv); in evaluation: "
            + ", ".join(f"{a} {b} {fmt(v)}" for (a, b), v in ev.items())
            + f". Criterion: velocity <= {W_TAU_ABOUT_ZERO}, dash >= {W_TAU_NONTRIVIAL} and above the velocity ones")
    # Each half is checked where measured: a velocity run far from 0 refutes the claim
    # whether or not the dash run exists yet.
    measured_vel = [v for v in vel.values() if np.isfinite(v)]
    verdicts = [v <= W_TAU_ABOUT_ZERO for v in measured_vel]
    if np.isfinite(dash):
        verdicts.append(dash >= W_TAU_NONTRIVIAL and all(dash > v for v in measured_vel))
    return _verdict(verdicts, len(vel) + 1), text


def claim_contact(tr: pd.DataFrame | None) -> tuple[str, str, dict | None]:
    """(4) the torque weight is higher while a foot is in contact than in flight."""
    if tr is None or tr.empty or "w_torque" not in tr:
        return "not measured", "no dash/flat/proposed eval/none traces with w_torque", None
    s = contact_vs_flight(tr, "w_torque")
    ratio = s["mean_contact"] / s["mean_flight"] if s["mean_flight"] > 0 else float("nan")
    text = (f"mean w_tau over (step, leg) pairs: foot in contact {s['mean_contact']:.4f} "
            f"(n={s['n_contact']}), in flight {s['mean_flight']:.4f} (n={s['n_flight']}), "
            f"ratio {fmt(ratio)}; contact mean higher in {s['robots_contact_higher']} of "
            f"{s['robots_compared']} robots (criterion: ratio >= {CONTACT_RATIO_MIN} and a majority of robots). "
            f"Also: correlation of w_tau with the number of feet down {fmt(s['corr_feet_down'])}; mean w_tau with "
            f"all four feet in the air {fmt(s['mean_all_feet_up'])} vs at least one down {fmt(s['mean_some_foot_down'])}")
    if not (np.isfinite(s["mean_contact"]) and np.isfinite(s["mean_flight"])):
        return "not measured", text, s
    ok = np.isfinite(ratio) and ratio >= CONTACT_RATIO_MIN and \
        2 * s["robots_contact_higher"] > s["robots_compared"]
    return ("supported" if ok else "not supported"), text, s


def claim_no_torque(metrics: pd.DataFrame) -> tuple[str, str]:
    """(5) removing the torque path lowers the dash's mean forward speed and mean air time."""
    vals = {}
    for tag in ("none", "no_torque"):
        for k in ("mean_vx", "mean_air_time"):
            vals[(tag, k)] = metric(metrics, "dash", "flat", "proposed", k, tag)[0]
    text = (f"mean vx {fmt(vals[('none', 'mean_vx')])} -> {fmt(vals[('no_torque', 'mean_vx')])} m/s, "
            f"mean air time {fmt(vals[('none', 'mean_air_time')])} -> "
            f"{fmt(vals[('no_torque', 'mean_air_time')])} s (with -> without torque)")
    if not all(np.isfinite(v) for v in vals.values()):
        return "not measured", text
    lower_v = vals[("no_torque", "mean_vx")] < vals[("none", "mean_vx")]
    lower_a = vals[("no_torque", "mean_air_time")] < vals[("none", "mean_air_time")]
    text += f"; speed {'lower' if lower_v else 'not lower'}, air time {'lower' if lower_a else 'not lower'}"
    return ("supported" if lower_v and lower_a else "not supported"), text


# --------------------------------------------------------------------------- README
def runs_markdown(summaries: pd.DataFrame, metrics: pd.DataFrame) -> str:
    out = []
    if not summaries.empty:
        rows = []
        for r in summaries.sort_values(["task", "terrain", "controller", "seed"]).to_dict("records"):
            rows.append([run_label(r["task"], r["terrain"], r["controller"]), str(r["seed"]),
                         str(r.get("scale", "n/a")), str(r.get("num_envs", "n/a")),
                         str(r.get("iterations", "n/a")), fmt(r.get("wall_s_total", r.get("wall_s_this_session")), 1),
                         fmt(r.get("final_mean_reward")), str(r.get("commit", "n/a"))])
        out.append("Training runs (summary.json; wall time summed over every session of the run, resumes included):\n\n"
                   + _md(["run", "seed", "scale", "robots", "iterations", "wall [s]", "final mean reward",
                          "commit"], rows))
    else:
        out.append("No training run has a summary.json.\n")
    if not metrics.empty:
        rows = []
        for r in metrics.sort_values(["task", "terrain", "controller", "seed", "tag"]).to_dict("records"):
            rows.append([run_label(r["task"], r["terrain"], r["controller"]), str(r["seed"]), r["tag"],
                         str(r.get("num_episodes", "n/a")), fmt(r.get("episode_s"), 1),
                         str(r.get("eval_seed", "n/a")), fmt(r.get("mean_return"), 2), fmt(r.get("fall_rate")),
                         fmt(r.get("mean_vx")), fmt(r.get("vx_rmse")), fmt(r.get("wall_s"), 1),
                         str(r.get("commit", "n/a"))])
        out.append("\nEvaluations (metrics.json; protocol none = plain, no_torque = torque path removed):\n\n" + _md(
            ["run", "seed", "protocol", "episodes", "episode [s]", "eval seed", "mean return", "fall rate",
             "mean vx [m/s]", "vx RMSE [m/s]", "wall [s]", "commit"], rows))
    else:
        out.append("\nNo evaluation has a metrics.json.\n")
    return "\n".join(out)


def final_weights_markdown(fw: pd.DataFrame) -> str:
    if fw.empty:
        return "No weights.csv with data.\n"
    rows = []
    for r in fw.to_dict("records"):
        rows.append([run_label(r["task"], r["terrain"], r["controller"]), str(r["seed"]), str(r["last_env_step"]),
                     fmt(r.get(W_POS, float("nan"))), fmt(r.get(W_TAU, float("nan")))])
    return _md(["run", "seed", "last env step", "final w_pos", "final w_tau"], rows)


def disagreements(t3: pd.DataFrame, t4: pd.DataFrame, claims: list[tuple[str, str, str]]) -> list[str]:
    out = []
    for name, t, ctrls, ratios in (("Table III", t3, T3_CONTROLLERS, ("proposed_over_mpc", "hybrid_over_proposed")),
                                   ("Table IV", t4, ("proposed", "hybrid"), ("proposed_over_hybrid",))):
        for terrain, r in t.to_dict("index").items():
            for c in ctrls:
                ours = r[f"{c}_return"]
                if not isinstance(ours, str):
                    out.append(f"{name} {terrain} {c}: return {ours:.2f} vs the paper's "
                               f"{r[f'{c}_return_paper']:.2f} (ratio {ours / r[f'{c}_return_paper']:.3f})")
            for q in ratios:
                if not isinstance(r[q], str):
                    out.append(f"{name} {terrain} {q.replace('_over_', '/')}: {r[q]:.3f} vs the paper's "
                               f"{r[q + '_paper']:.3f}")
    for num, title, verdict in claims:
        if verdict.startswith("not supported"):
            out.append(f"claim ({num}) \"{title}\" is not supported by our runs")
    return out


CLAIM_TITLES = (
    "MPC is best on velocity tracking",
    "proposed beats hybrid (velocity flat, uneven, dash)",
    "velocity policies drive w_tau to about 0 while the dash policy keeps it",
    "the torque weight concentrates at ground contact",
    "removing the torque path lowers dash speed and air time",
)


def _status_notes(out: Path) -> list[str]:
    """The hand-written STATUS.md beside the results (what is missing and why), if any."""
    p = out / "STATUS.md"
    return [p.read_text().rstrip(), ""] if p.exists() else []


def write_readme(out: Path, runs_root: Path, summaries, metrics, t3, t4, fw, figures: dict, claims) -> str:
    scales = sorted({str(s) for s in summaries.get("scale", pd.Series(dtype=str)).dropna()})
    seeds = sorted({int(s) for s in pd.concat([summaries.get("seed", pd.Series(dtype=int)),
                                                metrics.get("seed", pd.Series(dtype=int))]).dropna()})
    commits = sorted({str(c) for c in pd.concat([summaries.get("commit", pd.Series(dtype=str)),
                                                  metrics.get("commit", pd.Series(dtype=str))]).dropna()})
    run_cpus = sorted({int(c) for c in summaries.get("cpu_count", pd.Series(dtype=float)).dropna()})
    wall_key = "wall_s_total" if "wall_s_total" in summaries else "wall_s_this_session"
    wall = pd.to_numeric(summaries.get(wall_key, pd.Series(dtype=float)), errors="coerce").dropna()
    lines = [
        "# Results",
        "",
        f"Made by `python -m experiments.report --runs {runs_root} --out {out}` from the run files only.",
        "",
        *_status_notes(out),
        "## What was run",
        "",
        f"- Scale(s): {', '.join(scales) or 'n/a'}; seeds: {', '.join(map(str, seeds)) or 'n/a'}.",
        f"- Commit(s): {', '.join(commits) or 'n/a'}"
        + (" (`-dirty`: uncommitted changes, saved in each run's git/)." if any("dirty" in c for c in commits) else "."),
        f"- Machine: {os.cpu_count()} CPU cores (this report's machine)"
        + (f"; the training runs recorded {', '.join(map(str, run_cpus))} cores" if run_cpus else "") + ".",
        f"- Training wall time: {wall.sum():.0f} s in all over {len(wall)} runs."
        if len(wall) else "- Training wall time: n/a (no summary.json).",
        "",
        runs_markdown(summaries, metrics),
        "",
        "## Tables",
        "",
        "Returns are the sum over one 20 s evaluation episode of reward × policy step (0.02 s); the paper does"
        " not give its units, episode length or time step, so only the unit-free ratios can be compared"
        " directly with the paper's.",
        "",
        table3_markdown(t3),
        table4_markdown(t4),
        "## Figures",
        "",
    ]
    for name, (ok, caption) in figures.items():
        lines.append(f"![{caption}]({name})\n" if ok else f"- {name}: not produced ({caption}).\n")
    lines += ["Final training weights (mean of the last 10% of weights.csv rows; w_pos = joint-position vs IK"
              " weight, w_tau = direct-torque vs PD weight):", "", final_weights_markdown(fw), "",
              "## The paper's claims", ""]
    for num, title, verdict, text in claims:
        lines.append(f"{num}. **{title}: {verdict}.** {text}.")
    lines += ["", "## Where ours disagrees with the paper", ""]
    dis = disagreements(t3, t4, [(c[0], c[1], c[2]) for c in claims])
    lines += [f"- {d}" for d in dis] if dis else ["- nothing measured to compare."]
    text = "\n".join(lines) + "\n"
    (out / "README.md").write_text(text)
    return text


# --------------------------------------------------------------------------- main
def build(runs_root: Path, out: Path) -> dict:
    out.mkdir(parents=True, exist_ok=True)
    summaries, metrics, weights = load_summaries(runs_root), load_metrics(runs_root), load_weights(runs_root)
    t3, t4 = make_table3(metrics), make_table4(metrics)
    write_table(t3, table3_markdown(t3), out / "table3")
    write_table(t4, table4_markdown(t4), out / "table4")
    fw = final_weights(weights)
    tr_none = load_traces(runs_root, "dash", "flat", "proposed", "none")
    seed = int(tr_none.seed.iloc[0]) if tr_none is not None else None
    tr_abl = load_traces(runs_root, "dash", "flat", "proposed", "no_torque", seed=seed)

    figures = {}
    specs = [
        ("fig3_w_pos.png", lambda p: plot_w_pos(weights, p), "w_pos over training",
         "no weights.csv with a joint_position column"),
        ("fig4_w_tau.png", lambda p: plot_w_tau(weights, p), "w_tau over training",
         "no proposed weights.csv with a torque column"),
        ("fig5_dash_torque_weight_contacts.png", lambda p: plot_torque_contacts(tr_none, p),
         "dash torque weight and foot contacts", "no dash/flat/proposed eval/none traces.csv"),
        ("fig6_no_torque_ablation.png", lambda p: plot_no_torque(tr_none, tr_abl, p),
         "dash with vs without the torque path", "needs dash/flat/proposed traces of eval/none and eval/no_torque"),
    ]
    for name, fn, caption, missing in specs:
        ok = fn(out / name)
        figures[name] = (ok, caption if ok else missing)
        print(f"{'wrote' if ok else 'skipped'} {out / name}" + ("" if ok else f": {missing}"))

    v4, txt4, stats4 = claim_contact(tr_none)
    claims = [
        (1, CLAIM_TITLES[0], *claim_mpc_best(t3)),
        (2, CLAIM_TITLES[1], *claim_proposed_beats_hybrid(t3, t4)),
        (3, CLAIM_TITLES[2], *claim_w_tau(fw, metrics)),
        (4, CLAIM_TITLES[3], v4, txt4),
        (5, CLAIM_TITLES[4], *claim_no_torque(metrics)),
    ]
    write_readme(out, runs_root, summaries, metrics, t3, t4, fw, figures, claims)
    print(f"wrote {out / 'table3.csv'}, {out / 'table4.csv'}, {out / 'README.md'}")
    for num, title, verdict, _ in claims:
        print(f"claim ({num}) {title}: {verdict}")
    return {"table3": t3, "table4": t4, "figures": figures, "claims": claims, "contact": stats4}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/paper"), help="directory of <task>_<terrain>_<controller>/")
    ap.add_argument("--out", type=Path, default=Path("results"), help="where the tables, figures, README go")
    a = ap.parse_args(argv)
    if not a.runs.is_dir():
        print(f"note: --runs {a.runs} does not exist; every run is 'not run'")
    return build(a.runs, a.out)


if __name__ == "__main__":
    main()
