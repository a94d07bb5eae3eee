"""Loading the run files: the one place that knows the run-directory layout.

    <runs>/<task>_<terrain>_<controller>/seed<N>/summary.json, weights.csv   (training)
    <runs>/<task>_<terrain>_<controller>/seed<N>/eval/<tag>/metrics.json, traces.csv   (evaluation)

``<tag>`` is evaluate.eval_tag's ``<ablation>[_<engine>][_cmd<vx>_<vy>_<wz>][_seed<eval seed>][_n<robots>]
[_ep<s>s][_<policy file>]``. An evaluation's protocol is its tag without the eval seed: ``none``,
``no_torque``, ``none_mujoco`` (the sim-to-sim check), ``none_n8_ep5s`` (a quick look), ...;
the tables read ``none`` and ``no_torque``.

Settings. The loaders read the tables' runs (``setting=None``) or the runs of one setting of
experiments/plan.py's SETTINGS (``setting="motor_physics"``), found by the names their physics
gives them (plan.Setting.run_name); each row then names the engine its policy was trained on
(``trained_engine``), and ``engine_view`` reads one engine's evaluations of them as the
protocol frame the tables and claims take.

Seeds. A trained policy's seed is its training seed (the ``seed<N>`` directory); several
evaluations of one training seed under one protocol (e.g. two eval seeds) are averaged into
that seed's value. A controller without training (``trainable: false`` in its YAML: the MPC) has no training
seed: its evaluations of one cell under different ``eval_seed`` values are its seeds.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from a1_softmix.config import controller_trainable
from a1_softmix.checkpoints import checkpoints
from a1_softmix.sanity import BOUNDS, violations

TASKS = ("velocity", "dash")
TERRAINS = ("flat", "uneven")
LEGS = ("FR", "FL", "RR", "RL")
RUN_DIR = re.compile(r"^(velocity|dash)_(flat|uneven)_(.+)$")
SEED_DIR = re.compile(r"^seed(\d+)$")
SEED_PART = re.compile(r"_seed\d+")  # eval_tag's eval-seed part
SANITY_KEYS = tuple(BOUNDS)


def _other_physics() -> re.Pattern:
    """A run name's ending when it was trained on other physics than the tables'
    (config.run_name: _<engine>, _<actuator>, _friction<mu>, _restitution<e>)."""
    from a1_softmix.config import group_options
    from a1_softmix.sim.world import ENGINES

    parts = [re.escape(e) for e in ENGINES if e != "pybullet"]
    parts += [re.escape(a) for a in group_options("actuator") if a != "a1_motor"]
    parts += [r"friction[0-9.e+-]+", r"restitution[0-9.e+-]+"]  # config.RUN_NAME_PARTS of the ground
    parts += ["leg", "joint", r"mlp[0-9x]+", r"heads[0-9x]+(-[a-z][0-9x]+)*"]  # config.arch_part: another network
    return re.compile("(" + "|".join(f"_{p}" for p in parts) + ")+$")


OTHER_PHYSICS = _other_physics()


def parse_run_name(name: str) -> tuple[str, str, str] | None:
    """'velocity_flat_position_only' -> ('velocity', 'flat', 'position_only'); None if not a run
    of the tables, or a run trained on other physics ('dash_flat_proposed_mujoco_a1_dc_motor')."""
    m = RUN_DIR.match(name)
    if not m or OTHER_PHYSICS.search(m.group(3)):
        return None
    return (m.group(1), m.group(2), m.group(3))


def run_cell(name: str) -> tuple[str, str, str] | None:
    """(task, terrain, controller) of any run directory's name, its physics and network parts
    dropped: 'velocity_flat_mpc_mujoco_a1_dc_motor' -> ('velocity', 'flat', 'mpc'); None if
    not a run's name."""
    m = RUN_DIR.match(name)
    return None if not m else (m.group(1), m.group(2), OTHER_PHYSICS.sub("", m.group(3)))


def _setting_dirs(setting: str) -> dict[str, tuple[tuple[str, str, str], str]]:
    """run directory name -> ((task, terrain, controller), trained engine) of every cell a
    setting plans, its MPC cells included (under the tables' engine: evaluate.TABLES_ENGINE)."""
    from experiments import plan

    st = plan.SETTINGS[setting]
    cells, baselines = plan.setting_cells(st)
    out = {st.run_name(*c): (c, st.engine) for c in [*cells, *baselines]}
    if st.mpc:
        out.update({st.mpc_run_name(t, tr): ((t, tr, "mpc"), "pybullet") for t, tr in
                    {(t, tr) for t, tr, _ in plan.sweep_cells("mpc")}})
    return out


def find_runs(root: Path, setting: str | None = None) -> pd.DataFrame:
    """One row per <task>_<terrain>_<controller>/seed<seed> directory: task, terrain, controller, seed, path
    (and trained_engine, for a setting's runs)."""
    rows = []
    root = Path(root)
    if setting is not None and setting != "tables":
        for name, (key, engine) in _setting_dirs(setting).items():
            d = root / name
            for s in sorted(d.iterdir()) if d.is_dir() else []:
                m = SEED_DIR.match(s.name)
                if m and s.is_dir():
                    rows.append({"task": key[0], "terrain": key[1], "controller": key[2],
                                 "seed": int(m.group(1)), "path": s, "trained_engine": engine})
        return pd.DataFrame(rows, columns=["task", "terrain", "controller", "seed", "path", "trained_engine"])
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


def read_json(path: Path) -> dict | None:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return None


def _read_csv(path: Path) -> pd.DataFrame | None:
    if not Path(path).is_file():
        return None
    try:
        df = pd.read_csv(path)
    except (pd.errors.EmptyDataError, pd.errors.ParserError):
        return None
    return None if df.empty else df


def sanity_of(m: dict) -> tuple[bool, list[str]]:
    """(has sanity figures, names of broken bounds) of one metrics dict.

    The bounds recorded at evaluation (``sanity_violations``) and today's BOUNDS checked on the
    figures it has, together: a bound added since (the motor's off-curve share, its peak
    power) flags an old evaluation whose figure breaks it. An old metrics.json without
    figures breaks nothing."""
    has = "sanity_violations" in m or any(k in m for k in SANITY_KEYS)
    if not has:
        return False, []
    now = violations({k: m[k] for k in SANITY_KEYS if isinstance(m.get(k), (int, float))})
    recorded = [str(b) for b in m.get("sanity_violations") or []]
    return True, [k for k in SANITY_KEYS if k in now or k in recorded] + [b for b in recorded if b not in SANITY_KEYS]


def checkpoint_iteration(run: Path) -> int | None:
    """The iteration of a run directory's latest rsl-rl checkpoint (model_<it>.pt); None if it has none."""
    found = checkpoints(run)
    return found[-1][0] if found else None


def load_summaries(root: Path, setting: str | None = None) -> pd.DataFrame:
    """One row per training run with a summary.json (its keys as columns)."""
    rows = []
    for r in find_runs(root, setting).itertuples():
        s = read_json(r.path / "summary.json")
        if s is not None:
            rows.append({"task": r.task, "terrain": r.terrain, "controller": r.controller,
                         "seed": r.seed, **s})
    return pd.DataFrame(rows)


def wall_s(summaries: pd.DataFrame) -> pd.Series:
    """Each run's training wall time [s]: every session (wall_s_total), or for a run whose
    summary.json predates that key, its one session."""
    def col(k: str) -> pd.Series:
        return pd.to_numeric(summaries.get(k, pd.Series(index=summaries.index, dtype=float)), errors="coerce")
    return col("wall_s_total").combine_first(col("wall_s_this_session"))


def machine_wall_s(summaries: pd.DataFrame) -> pd.Series:
    """Each run's share of the machine's time [s]: its wall time, halved for a run trained with
    one worker, which shared the two cores with another training (as make reproduce runs them)."""
    workers = [r["speed"].get("num_workers") if isinstance(r.get("speed"), dict) else None
               for r in summaries.to_dict("records")]
    share = pd.Series([0.5 if w == 1 else 1.0 for w in workers], index=summaries.index, dtype=float)
    return wall_s(summaries) * share


def setup_label(summary: dict | None, config: dict | None = None) -> str:
    """'isaacgymenvs, a1_motor' from a summary.json, or for a run still training (no summary)
    from its Hydra config; runs from before recipes and actuator models were recorded trained
    with legged_gym's PPO settings on the ideal physics."""
    s = summary or {}
    if not s and config:
        s = {"recipe": (config.get("train") or {}).get("recipe"), "actuator": config.get("actuator")}
    actuator = (s.get("actuator") or {}).get("name") if isinstance(s.get("actuator"), dict) else None
    return f"{s.get('recipe') or 'legged_gym'}, {actuator or 'ideal'}"


def run_config(run: Path) -> dict | None:
    """A run's Hydra config (.hydra/config.yaml while in runs/, config.yaml once collected)."""
    for p in (run / ".hydra" / "config.yaml", run / "config.yaml"):
        if p.exists():
            return yaml.safe_load(p.read_text())
    return None


def load_training(root: Path) -> pd.DataFrame:
    """Every run's training.csv (one row per PPO iteration) with task, terrain, controller,
    seed and setup (``setup_label``, plus ", in progress" for a run without summary.json)
    columns; empty if no run has one."""
    frames = []
    for r in find_runs(root).itertuples():
        df = _read_csv(r.path / "training.csv")
        if df is not None and len(df):
            summary = read_json(r.path / "summary.json")
            setup = setup_label(summary, run_config(r.path)) + ("" if summary else ", in progress")
            frames.append(df.assign(task=r.task, terrain=r.terrain, controller=r.controller, seed=r.seed,
                                    setup=setup))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def load_metrics(root: Path, setting: str | None = None) -> pd.DataFrame:
    """One row per eval/<tag>/metrics.json: task, terrain, controller, seed, tag, protocol,
    eval_path, has_sanity, sanity_broken + its keys.

    The run's identity comes from its directory names (the JSON's own task/terrain/controller
    keys are kept as json_task etc.); ``protocol`` from its ablation and command (the tag
    when it has no ablation key)."""
    rows = []
    for r in find_runs(root, setting).itertuples():
        ev = r.path / "eval"
        if not ev.is_dir():
            continue
        for t in sorted(ev.iterdir()):
            m = read_json(t / "metrics.json")
            if m is None:
                continue
            has, broken = sanity_of(m)
            # the directory's tag (evaluate.eval_tag) without its eval seed: evaluations that
            # differ only in eval seed (the MPC's seeds) are one protocol; another engine, robot
            # count, episode length or policy file is another protocol (none_mujoco, ...)
            protocol = SEED_PART.sub("", t.name)
            m = {(f"json_{k}" if k in ("task", "terrain", "controller") else k): v for k, v in m.items()}
            rows.append({"task": r.task, "terrain": r.terrain, "controller": r.controller,
                         "seed": r.seed, "tag": t.name, "protocol": protocol, "eval_path": t, **m,
                         "has_sanity": has, "sanity_broken": broken,
                         "trained_engine": getattr(r, "trained_engine", "pybullet")})
    return pd.DataFrame(rows)


ENGINE_PART = re.compile(r"^(none|no_torque)_(pybullet|mujoco)(?=_|$)")  # evaluate.eval_tag's engine part


def engine_view(metrics: pd.DataFrame, engine: str) -> pd.DataFrame:
    """The evaluations that ran on ``engine`` (a tag's engine part, else the engine the policy
    was trained on), their protocol read without the engine: the frame the tables and the
    claims take, for one engine's evaluations of one setting's runs."""
    if metrics.empty or "protocol" not in metrics:
        return metrics.iloc[0:0]
    parts = metrics.protocol.str.extract(ENGINE_PART)
    ran_on = parts[1].fillna(metrics.get("trained_engine", pd.Series("pybullet", index=metrics.index)))
    if "engine" in metrics:  # the engine metrics.json records must be the one its folder names
        bad = metrics.engine.notna() & (metrics.engine != ran_on)
        if bad.any():
            r = metrics[bad].iloc[0]
            raise ValueError(f"{r.get('eval_path', r.get('tag'))}: metrics.json records engine {r.engine!r},"
                             f" its folder's name says {ran_on[bad].iloc[0]!r}")
    m = metrics[ran_on == engine].copy()
    m["protocol"] = m.protocol.str.replace(ENGINE_PART, lambda x: x.group(1), regex=True)
    return m


def load_weights(root: Path, setting: str | None = None) -> pd.DataFrame:
    """All weights.csv rows, long by run: task, terrain, controller, seed, finished, env_step, <members...>.

    ``finished`` is whether the run has its summary.json (training ended); a run still in
    progress is drawn in the figures but kept out of the final weights and the claims."""
    frames = []
    for r in find_runs(root, setting).itertuples():
        df = _read_csv(r.path / "weights.csv")
        if df is None or "env_step" not in df:
            continue
        frames.append(df.assign(task=r.task, terrain=r.terrain, controller=r.controller, seed=r.seed,
                                finished=(r.path / "summary.json").is_file()))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def load_all_traces(root: Path, task: str, terrain: str, controller: str,
                    tag: str = "none", setting: str | None = None) -> dict[int, pd.DataFrame]:
    """{seed: traces.csv of eval/<tag>} for every seed of one run that has it (each with a seed column)."""
    runs = find_runs(root, setting)
    runs = runs[(runs.task == task) & (runs.terrain == terrain) & (runs.controller == controller)]
    out = {}
    for r in runs.sort_values("seed").itertuples():
        d = r.path / "eval" / tag  # a run's traces.csv, or the copy collected into results/
        df = _read_csv(d / "traces.csv") if (d / "traces.csv").is_file() else _read_csv(d / "traces.csv.gz")
        if df is not None:
            out[int(r.seed)] = df.assign(seed=r.seed)
    return out


def load_traces(root: Path, task: str, terrain: str, controller: str, tag: str = "none",
                seed: int | None = None, setting: str | None = None) -> pd.DataFrame | None:
    """traces.csv of one eval (the lowest seed that has it, unless seed is given), with a seed column."""
    all_ = load_all_traces(root, task, terrain, controller, tag, setting)
    if seed is not None:
        return all_.get(int(seed))
    return all_[min(all_)] if all_ else None


# --------------------------------------------------------------------------- seeds of one cell
def seed_table(metrics: pd.DataFrame, task: str, terrain: str, controller: str,
               protocol: str = "none") -> pd.DataFrame:
    """One row per seed of one cell: unit (the seed), unit_kind ('seed' or 'eval seed'),
    the numeric metrics.json keys (mean over that seed's evaluations), n_evals, has_sanity
    (every evaluation of the seed has sanity figures), sanity_broken (union of broken bounds) and
    commits (those its evaluations ran at)."""
    cols = ["unit", "unit_kind", "n_evals", "has_sanity", "sanity_broken", "commits"]
    if metrics.empty:
        return pd.DataFrame(columns=cols)
    m = metrics[(metrics.task == task) & (metrics.terrain == terrain)
                & (metrics.controller == controller) & (metrics.protocol == protocol)]
    if m.empty:
        return pd.DataFrame(columns=cols)
    if not controller_trainable(controller):  # its seeds are evaluation seeds
        kind = "eval seed"
        unit = pd.to_numeric(m["eval_seed"], errors="coerce") if "eval_seed" in m else m["seed"]
        unit = unit.fillna(m["seed"]).astype(int)
    else:
        kind, unit = "seed", m["seed"].astype(int)
    rows = []
    for u, g in m.groupby(unit.to_numpy(), sort=True):
        row = {"unit": int(u), "unit_kind": kind, "n_evals": len(g),
               "has_sanity": bool(g["has_sanity"].all()),
               "sanity_broken": sorted({b for lst in g["sanity_broken"] for b in lst}),
               "commits": sorted({str(c) for c in g["commit"].dropna()}) if "commit" in g else []}
        for k in g.columns:
            if k in cols or k in ("seed", "task", "terrain", "controller", "eval_seed"):
                continue
            vals = [x for x in g[k] if x is not None and not (isinstance(x, float) and np.isnan(x))]
            if vals and all(isinstance(x, (int, float, np.number)) and not isinstance(x, (bool, np.bool_))
                            for x in vals):
                row[k] = float(np.mean(vals))
        rows.append(row)
    return pd.DataFrame(rows)


def seed_values(metrics: pd.DataFrame, task: str, terrain: str, controller: str, key: str,
                protocol: str = "none") -> pd.Series:
    """{seed: value} of one metrics.json key for one cell (seeds without it left out)."""
    st = seed_table(metrics, task, terrain, controller, protocol)
    if st.empty or key not in st:
        return pd.Series(dtype=float)
    return st.set_index("unit")[key].dropna().astype(float)
