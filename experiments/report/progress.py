"""How far the plan (experiments/plan.py) has got, from the run files alone.

Each training ``make reproduce`` runs is 'evaluated' (a metrics.json of the plain protocol),
'trained' (summary.json, no evaluation yet), 'training' (a checkpoint under --runs, or its
stash in <out>/in_progress/, at the iteration of the latest), or 'not started'; each MPC
evaluation seed is 'evaluated' or 'not started'. Every setting of plan.SETTINGS has its rows
(``setting``): its runs are found by their physics' names (plan.Setting.run_name), its
evaluations by the protocol's folder in its training engine (eval/none, and eval/no_torque).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from experiments import plan

from .runs import checkpoint_iteration, machine_wall_s, seed_values
from .text import fmt, md_table, run_label

STATES = ("evaluated", "trained", "training", "not started")


def _return(metrics: pd.DataFrame, task: str, terrain: str, controller: str, seed: int,
            protocol: str = "none") -> float | None:
    """Mean return of one seed (the MPC's: eval seed) under a protocol; None where not evaluated."""
    v = seed_values(metrics, task, terrain, controller, "mean_return", protocol).get(seed)
    return None if v is None else float(v)


def _file_return(run: Path, tag: str) -> float | None:
    """mean_return of run/eval/<tag>/metrics.json; None where it is not there."""
    f = run / "eval" / tag / "metrics.json"
    if not f.is_file():
        return None
    v = json.loads(f.read_text()).get("mean_return")
    return None if v is None else float(v)


def progress(metrics: pd.DataFrame, runs_root: Path, stash_root: Path | None, scale: str,
             settings: tuple[str, ...] = ("tables",)) -> pd.DataFrame:
    """One row per planned training or MPC evaluation seed of each setting named: setting, task,
    terrain, controller, seed, seed_kind ('seed' or 'eval seed'), state (one of STATES),
    iteration (training only), mean_return and no_torque_return (the ablation's, where it was
    evaluated). The tables' returns come from ``metrics``, the other settings' from their files."""
    rows = []
    for name in settings:
        rows += _setting_rows(plan.SETTINGS[name], metrics, Path(runs_root), stash_root, scale)
    return pd.DataFrame(rows)


def _setting_rows(st, metrics, runs_root: Path, stash_root, scale: str) -> list[dict]:
    tables = st.name == "tables"
    rows = []
    for task, terrain, controller, seed in plan.trainings(scale, st.name):
        name = st.run_name(task, terrain, controller)
        run = runs_root / name / f"seed{seed}"
        if tables:
            ret, abl = (_return(metrics, task, terrain, controller, seed, p) for p in ("none", "no_torque"))
        else:
            ret, abl = _file_return(run, "none"), _file_return(run, "no_torque")
        it = None
        if ret is not None:
            state = "evaluated"
        elif (run / "summary.json").is_file():
            state = "trained"
        else:
            its = [checkpoint_iteration(run)]
            if stash_root is not None:
                its.append(checkpoint_iteration(Path(stash_root) / name / f"seed{seed}"))
            its = [i for i in its if i is not None]
            it = max(its) if its else None
            state = "training" if it is not None else "not started"
        rows.append({"setting": st.name, "task": task, "terrain": terrain, "controller": controller, "seed": seed,
                     "seed_kind": "seed", "state": state, "iteration": it, "mean_return": ret,
                     "no_torque_return": abl})
    default_seed = plan.MPC_EVAL_SEEDS[scale][0]
    for task, terrain, controller, seed in plan.mpc_evaluations(scale, st.name):
        if tables:
            ret = _return(metrics, task, terrain, controller, seed)
        else:  # the MPC's folder is under the tables' engine: its tag names the engine it ran on
            tag = "none" + ("" if st.engine == "pybullet" else f"_{st.engine}") + (
                "" if seed == default_seed else f"_seed{seed}")
            ret = _file_return(runs_root / st.mpc_run_name(task, terrain) / "seed1", tag)
        rows.append({"setting": st.name, "task": task, "terrain": terrain, "controller": controller, "seed": seed,
                     "seed_kind": "eval seed", "state": "evaluated" if ret is not None else "not started",
                     "iteration": None, "mean_return": ret, "no_torque_return": None})
    return rows


def time_left(prog: pd.DataFrame, summaries: pd.DataFrame, scale: str) -> tuple[int, float | None]:
    """(PPO iterations left, machine hours they take) over the planned trainings not yet trained.

    The pace of each is the median machine seconds per iteration (runs.machine_wall_s over its
    iterations, resumes included) of the finished trainings on its task and terrain, else of
    all finished trainings; hours are None where none has finished."""
    total = plan.iterations(scale)
    todo = prog[(prog.seed_kind == "seed") & prog.state.isin(["training", "not started"])]
    # checkpoint model_<i>.pt holds iterations 0..i, so a resume starts at i + 1
    left = {(r.task, r.terrain, r.controller, r.seed): total - (0 if pd.isna(r.iteration) else int(r.iteration) + 1)
            for r in todo.itertuples()}
    n = int(sum(left.values()))
    if summaries is None or summaries.empty or n == 0:
        return n, (0.0 if n == 0 else None)
    pace = (machine_wall_s(summaries) / pd.to_numeric(summaries["iterations"], errors="coerce")).dropna()
    if pace.empty:
        return n, None
    by_cell = pace.groupby([summaries.loc[pace.index, "task"], summaries.loc[pace.index, "terrain"]]).median()
    s_per_it = {k: float(by_cell.get((k[0], k[1]), pace.median())) for k in left}
    return n, sum(left[k] * s_per_it[k] for k in left) / 3600


def _left_sentence(n_left: int, hours: float | None, summaries: pd.DataFrame, scale: str) -> str:
    """What is left to train, in iterations and machine hours, and the plan's total."""
    spent = float(machine_wall_s(summaries).sum() / 3600) if not summaries.empty else 0.0
    if n_left == 0:
        return f"Left to train: nothing; the trainings took {spent:.1f} h of this machine (summary.json)."
    if hours is None:
        return f"Left to train: {n_left} iterations (no finished training to price them by)."
    return (f"Left to train: {n_left} iterations, about {hours:.1f} h of the machine at the pace of the finished"
            " trainings on each task and terrain (median summary.json wall time per iteration, resumes included;"
            f" a one-worker run beside another counts half); with the {spent:.1f} h the finished trainings took,"
            f" the tables' trainings at {scale} scale take about {spent + hours:.0f} h of this machine.")


def _entry(r) -> str:
    if r.state == "evaluated":
        abl = f"; no torque {fmt(r.no_torque_return, 2)}" if pd.notna(r.no_torque_return) else ""
        return f"{r.seed} ({fmt(r.mean_return, 2)}{abl})"
    if r.state == "training":
        return f"{r.seed} (iteration {int(r.iteration)})"
    return str(r.seed)


def progress_markdown(prog: pd.DataFrame, scale: str, summaries: pd.DataFrame | None = None,
                      setting_summaries: dict | None = None, open_trained: tuple[int, int] | None = None) -> str:
    """The README's progress section: a count line per setting with what is left (time_left,
    given that setting's summaries: ``summaries`` for the tables, ``setting_summaries[name]``
    for the others), the open questions' count (``open_trained``: finished, planned) and one row
    per cell, seeds by state."""
    if "setting" not in prog:
        prog = prog.assign(setting="tables")
    tr = prog[(prog.seed_kind == "seed") & (prog.setting == "tables")]
    mpc = prog[(prog.seed_kind == "eval seed") & (prog.setting == "tables")]
    n = tr.state.value_counts()
    head = (f"Of the {len(tr)} trainings of the `tables` setting at {scale} scale (experiments/plan.py SETTINGS;"
            " `make reproduce` runs every setting, `SETTINGS=tables` this one):"
            f" {n.get('evaluated', 0)} trained and evaluated, {n.get('trained', 0)} trained and not yet"
            f" evaluated, {n.get('training', 0)} under way (resumable: the iteration of the last checkpoint),"
            f" {n.get('not started', 0)} not started. The MPC, which has no training:"
            f" {int((mpc.state == 'evaluated').sum())} of {len(mpc)} evaluation seeds."
            " Returns: the plain protocol, and where run the no-torque ablation (64 robots × 20 s at paper scale).")
    if summaries is not None:
        head += " " + _left_sentence(*time_left(prog[prog.setting == "tables"], summaries, scale), summaries, scale)
    for name, g in prog[prog.setting != "tables"].groupby("setting", sort=False):
        t, m = g[g.seed_kind == "seed"], g[g.seed_kind == "eval seed"]
        k = t.state.value_counts()
        head += (f"\n\nUnder `{name}` ({plan.SETTINGS[name].about}; its runs are named"
                 f" `{plan.SETTINGS[name].run_name('<task>', '<terrain>', '<controller>')}`): of its {len(t)} trainings"
                 f" {k.get('evaluated', 0)} trained and evaluated in {plan.SETTINGS[name].engine},"
                 f" {k.get('trained', 0)} trained and not yet evaluated, {k.get('training', 0)} under way,"
                 f" {k.get('not started', 0)} not started"
                 + (f"; the MPC: {int((m.state == 'evaluated').sum())} of {len(m)} evaluation seeds." if len(m) else "."))
        mine = (setting_summaries or {}).get(name)
        if mine is not None:
            n_left, hours = time_left(g, mine, scale)
            head += (f" Left to train: {n_left} iterations" + ("." if n_left == 0 else
                     f", about {hours:.1f} h of the machine at the pace of its finished trainings." if hours is not None
                     else " (none finished to price them by)."))
    if open_trained is not None:
        head += (f"\n\nThe open questions (`make reproduce SETTINGS=open_questions`, under `{plan.OPEN_SETTING}`,"
                 f" experiments/plan.py VARIANTS): {open_trained[0]} of {open_trained[1]} trainings finished.")
    rows = []
    for (setting, task, terrain, controller), g in prog.groupby(["setting", "task", "terrain", "controller"], sort=False):
        kind = g.seed_kind.iloc[0]
        cells = ["; ".join(_entry(r) for r in g.itertuples() if r.state == s) or "—" for s in STATES]
        rows.append([run_label(task, terrain, controller) + (" (eval seeds)" if kind == "eval seed" else "")
                     + ("" if setting == "tables" else f" [{setting}]"), *cells])
    return head + "\n\n" + md_table(["cell", "evaluated (return)", "trained, not evaluated",
                                      "training (iteration)", "not started"], rows)
