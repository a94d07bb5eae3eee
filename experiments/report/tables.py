"""Tables III (velocity tracking) and IV (dash): per seed, and mean ± 95% interval over seeds.

Each controller's cells: return (ours and the paper's), fall rate, real speed (the length of
the trunk's world-frame path over time, from the sanity figures; '—' when the metrics.json
predates them), the task's tracking figure, the seed count and a sanity column; '†' marks a
cell whose policy breaks a physics sanity bound (see marks.py). Ratios are of the seed means
(no interval)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import marks
from .runs import TERRAINS, seed_table, seed_values
from .stats import t_interval
from .text import MISSING, NOT_RUN, fmt, fmt_ci, md_table, run_label, short_commit

# The paper's Table III (velocity tracking) and Table IV (dash); units not stated there.
PAPER_T3 = {
    "flat": {"proposed": 55.53, "hybrid": 39.58, "mpc": 64.36},
    "uneven": {"proposed": 44.51, "hybrid": 24.13, "mpc": 62.63},
}
PAPER_T4 = {"flat": {"proposed": 80.9, "hybrid": 35.65}}
T3_CONTROLLERS = ("proposed", "hybrid", "mpc")
T4_CONTROLLERS = ("proposed", "hybrid", "position_only")
# The unit-free ratio columns of each table (ours and, with _paper, the paper's)
T3_RATIOS = ("proposed_over_mpc", "hybrid_over_proposed")
T4_RATIOS = ("proposed_over_hybrid",)
# (column suffix, metrics.json key): every table cell is one of these, mean ± interval over seeds
T3_KEYS = (("return", "mean_return"), ("fall_rate", "fall_rate"), ("real_speed", "real_speed_m_s"),
           ("vx_rmse", "vx_rmse"))
T4_KEYS = (("return", "mean_return"), ("fall_rate", "fall_rate"), ("real_speed", "real_speed_m_s"),
           ("net_speed", "net_speed_m_s"), ("mean_vx", "mean_vx"))
# sanity figures an older metrics.json lacks: shown as MISSING, not as 'n/a'
SANITY_KEYS = ("real_speed_m_s", "net_speed_m_s")
NAMES = {"return": "return", "fall_rate": "fall rate", "real_speed": "real speed [m/s]",
         "net_speed": "net speed [m/s]",
         "vx_rmse": "vx RMSE [m/s]", "mean_vx": "mean vx [m/s]"}
CI_NOTE = ("ours: mean ± half-width of the 95% interval over seeds (Student t over the seed means,"
           " t_{0.975,n-1}·s/√n; the MPC's seeds are its evaluation seeds); one seed: its value, no interval."
           " Ratios are of the seed means. real speed: the length of the trunk's world-frame path"
           " from 1 s into the episode over the time since, from the sanity figures (— where the"
           " metrics.json predates them): ground actually covered, not a velocity reading, checked"
           " against the 4 m/s bound. net speed: the straight-line distance over the same time; a"
           " robot running a circle shows a net speed far below its real speed.")


def metric(metrics: pd.DataFrame, task: str, terrain: str, controller: str, key: str,
           tag: str = "none") -> tuple[float, int]:
    """(mean over seeds, number of seeds) of one metrics.json key under one protocol; (nan, 0) when not run."""
    v = seed_values(metrics, task, terrain, controller, key, tag)
    return (float(v.mean()), int(len(v))) if len(v) else (float("nan"), 0)


def _ratio(a, b):
    if isinstance(a, str) or isinstance(b, str) or not np.isfinite(a) or not np.isfinite(b) or b == 0:
        return NOT_RUN
    return a / b


def cell(metrics: pd.DataFrame, task: str, terrain: str, controller: str, keys, prefix: str) -> dict:
    """One controller's cells of a row: {prefix_col: mean, prefix_col_ci95: half-width, ...,
    prefix_seeds, prefix_sanity}; 'not run' without evaluations, '—' for a figure none has."""
    st = seed_table(metrics, task, terrain, controller)
    out = {}
    n = len(st) if "mean_return" in st else 0
    for col, key in keys:
        if not n:
            out[f"{prefix}_{col}"], out[f"{prefix}_{col}_ci95"] = NOT_RUN, NOT_RUN
            continue
        iv = t_interval(st[key]) if key in st else t_interval([])
        missing = MISSING if key in SANITY_KEYS else "n/a"
        out[f"{prefix}_{col}"] = iv.mean if iv.n else missing
        out[f"{prefix}_{col}_ci95"] = iv.half if iv.n else missing
    out[f"{prefix}_seeds"] = n
    out[f"{prefix}_sanity"] = marks.sanity_cell(st) if n else NOT_RUN
    return out


def make_table3(metrics: pd.DataFrame) -> pd.DataFrame:
    """Velocity tracking, rows flat and uneven (index 'terrain').

    Per controller c in proposed/hybrid/mpc: c_return (mean over seeds), c_return_ci95,
    c_return_paper, c_fall_rate(_ci95), c_real_speed(_ci95), c_vx_rmse(_ci95), c_seeds,
    c_sanity; then the ratios proposed/MPC and hybrid/proposed, ours and the paper's."""
    rows = []
    for terrain in TERRAINS:
        row = {"terrain": terrain}
        for c in T3_CONTROLLERS:
            cells = cell(metrics, "velocity", terrain, c, T3_KEYS, c)
            row.update(cells)
            row[f"{c}_return_paper"] = PAPER_T3[terrain][c]
        p = PAPER_T3[terrain]
        row["proposed_over_mpc"] = _ratio(row["proposed_return"], row["mpc_return"])
        row["proposed_over_mpc_paper"] = p["proposed"] / p["mpc"]
        row["hybrid_over_proposed"] = _ratio(row["hybrid_return"], row["proposed_return"])
        row["hybrid_over_proposed_paper"] = p["hybrid"] / p["proposed"]
        rows.append(row)
    return pd.DataFrame(rows).set_index("terrain")


def make_table4(metrics: pd.DataFrame) -> pd.DataFrame:
    """Dash on flat ground, one row (index 'terrain'): proposed, hybrid and position_only (when
    it was run): c_return(_ci95), c_return_paper (proposed, hybrid), c_mean_vx(_ci95),
    c_fall_rate(_ci95), c_real_speed(_ci95), c_seeds, c_sanity; proposed_over_hybrid ours and
    the paper's."""
    controllers = ["proposed", "hybrid"]
    if metric(metrics, "dash", "flat", "position_only", "mean_return")[1]:
        controllers.append("position_only")
    row = {"terrain": "flat"}
    for c in controllers:
        row.update(cell(metrics, "dash", "flat", c, T4_KEYS, c))
        if c in PAPER_T4["flat"]:
            row[f"{c}_return_paper"] = PAPER_T4["flat"][c]
    row["proposed_over_hybrid"] = _ratio(row["proposed_return"], row["hybrid_return"])
    row["proposed_over_hybrid_paper"] = PAPER_T4["flat"]["proposed"] / PAPER_T4["flat"]["hybrid"]
    return pd.DataFrame([row]).set_index("terrain")


EXTRA_KEYS = (*T3_KEYS, ("mean_vx", "mean_vx"))


def _in_paper_tables(task: str, terrain: str, controller: str) -> bool:
    if task == "velocity":
        return terrain in TERRAINS and controller in T3_CONTROLLERS
    return terrain == "flat" and controller in T4_CONTROLLERS


def make_extra_table(metrics: pd.DataFrame) -> pd.DataFrame:
    """The cells run beyond the paper's tables (the velocity/flat joint-PD baseline, say), plain
    protocol: one row per (task, terrain, controller) with the cells of ``cell``."""
    if metrics.empty:
        return pd.DataFrame()
    rows = [{"run": run_label(*k), **cell(metrics, *k, EXTRA_KEYS, "c")} for k in _extra_cells(metrics)]
    return pd.DataFrame(rows).set_index("run") if rows else pd.DataFrame()


def _extra_cells(metrics: pd.DataFrame) -> list[tuple[str, str, str]]:
    """(task, terrain, controller) of every plain-protocol cell outside the paper's tables."""
    m = metrics[metrics.protocol == "none"]
    return [k for k in sorted({(r.task, r.terrain, r.controller) for r in m.itertuples()})
            if not _in_paper_tables(*k)]


def seeds_extra(metrics: pd.DataFrame) -> pd.DataFrame:
    parts = [make_seed_table(metrics, t, (g,), (c,), EXTRA_KEYS) for t, g, c in _extra_cells(metrics)]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame()


def extra_markdown(t: pd.DataFrame, metrics: pd.DataFrame | None = None) -> str:
    if t.empty:
        return ""
    rows = [[run, _v(r, "c", "return", 2) + _mark(r, "c"), _v(r, "c", "fall_rate"), _v(r, "c", "real_speed"),
             _v(r, "c", "mean_vx"), _v(r, "c", "vx_rmse"), fmt(r["c_seeds"]), fmt(r["c_sanity"])]
            for run, r in t.to_dict("index").items()]
    text = ("Beyond the paper's tables (no paper numbers to compare): other controllers, same protocol\n\n"
            + md_table(["run", "return", "fall rate", "real speed [m/s]", "mean vx [m/s]", "vx RMSE [m/s]",
                        "seeds", "sanity"], rows))
    if metrics is not None:
        text += "\nPer seed\n\n" + seeds_markdown(seeds_extra(metrics), EXTRA_KEYS)
    return text + "\n"


def make_seed_table(metrics: pd.DataFrame, task: str, terrains, controllers, keys) -> pd.DataFrame:
    """One row per (terrain, controller, seed) that was run: seed kind and number, each key, sanity
    and the commit its evaluation ran at."""
    rows = []
    for terrain in terrains:
        for c in controllers:
            st = seed_table(metrics, task, terrain, c)
            for r in st.to_dict("records"):
                row = {"terrain": terrain, "controller": c, "seed_kind": r["unit_kind"], "seed": r["unit"]}
                for col, key in keys:
                    v = r.get(key, float("nan"))
                    row[col] = MISSING if key in SANITY_KEYS and not np.isfinite(v) else v
                one = st[st.unit == r["unit"]]
                row["sanity"] = marks.sanity_cell(one)
                row["commit"] = ", ".join(short_commit(c) for c in r["commits"]) or MISSING
                rows.append(row)
    cols = ["terrain", "controller", "seed_kind", "seed", *[c for c, _ in keys], "sanity", "commit"]
    return pd.DataFrame(rows, columns=cols)


def seeds3(metrics):
    return make_seed_table(metrics, "velocity", TERRAINS, T3_CONTROLLERS, T3_KEYS)


def seeds4(metrics):
    return make_seed_table(metrics, "dash", ("flat",), T4_CONTROLLERS, T4_KEYS)


# --------------------------------------------------------------------------- markdown
def _mark(r: dict, c: str) -> str:
    return marks.MARK if marks.is_marked(r.get(f"{c}_sanity")) else ""


def _v(r: dict, c: str, col: str, digits: int = 3) -> str:
    return fmt_ci(r[f"{c}_{col}"], r.get(f"{c}_{col}_ci95"), digits)


def _ret(r: dict, c: str, paper: bool) -> str:
    s = _v(r, c, "return", 2) + _mark(r, c)
    return s + (f" / {fmt(r[f'{c}_return_paper'], 2)}" if paper else "")


def _footnotes(metrics, task: str, terrain_controllers) -> str:
    notes = [marks.footnote(run_label(task, t, c), seed_table(metrics, task, t, c)) for t, c in terrain_controllers]
    return marks.footnotes_markdown([n for n in notes if n])


def seeds_markdown(seeds: pd.DataFrame, keys) -> str:
    if seeds.empty:
        return "Per seed: nothing run.\n"
    rows = [[r["terrain"], r["controller"], f"{r['seed_kind']} {r['seed']}",
             *[fmt(r[col], 2 if col == "return" else 3) for col, _ in keys], r["sanity"], r["commit"]]
            for r in seeds.to_dict("records")]
    return md_table(["terrain", "controller", "seed", *[NAMES[c] for c, _ in keys], "sanity", "commit"], rows)


def table3_markdown(t3: pd.DataFrame, metrics: pd.DataFrame | None = None) -> str:
    rows = t3.to_dict("index")
    header = ["terrain"]
    for c in T3_CONTROLLERS:
        name = "MPC" if c == "mpc" else c
        header += [f"{name} return (ours / paper)", f"{name} fall rate", f"{name} real speed [m/s]"]
    header += ["proposed/MPC (ours / paper)", "hybrid/proposed (ours / paper)"]
    ret = md_table(header, [
        [terrain, *[x for c in T3_CONTROLLERS for x in (_ret(r, c, True), _v(r, c, "fall_rate"),
                                                         _v(r, c, "real_speed"))],
         f"{fmt(r['proposed_over_mpc'])} / {fmt(r['proposed_over_mpc_paper'])}",
         f"{fmt(r['hybrid_over_proposed'])} / {fmt(r['hybrid_over_proposed_paper'])}"]
        for terrain, r in rows.items()])
    extra = md_table(
        ["terrain", *[f"{c} {k}" for c in T3_CONTROLLERS for k in ("vx RMSE [m/s]", "seeds", "sanity")]],
        [[terrain, *[x for c in T3_CONTROLLERS for x in (_v(r, c, "vx_rmse"), fmt(r[f"{c}_seeds"]),
                                                          fmt(r[f"{c}_sanity"]))]]
         for terrain, r in rows.items()])
    text = ("Table III, velocity tracking: mean episode return (ours / paper's), fall rate (share of"
            " episodes ending in a fall) and real speed\n\n" + ret
            + "\nForward-velocity tracking error, seeds and physics sanity\n\n" + extra)
    if metrics is not None:
        text += "\nTable III per seed\n\n" + seeds_markdown(seeds3(metrics), T3_KEYS)
        text += _footnotes(metrics, "velocity", [(t, c) for t in TERRAINS for c in T3_CONTROLLERS])
    return text + "\n" + CI_NOTE + "\n"


def table4_markdown(t4: pd.DataFrame, metrics: pd.DataFrame | None = None) -> str:
    controllers = [c for c in T4_CONTROLLERS if f"{c}_return" in t4]
    header = ["terrain"]
    for c in controllers:
        header += [f"{c} return (ours / paper)" if f"{c}_return_paper" in t4 else f"{c} return (ours)",
                   f"{c} fall rate", f"{c} real speed [m/s]", f"{c} mean vx [m/s]", f"{c} seeds", f"{c} sanity"]
    header.append("proposed/hybrid (ours / paper)")
    rows = []
    for terrain, r in t4.to_dict("index").items():
        row = [terrain]
        for c in controllers:
            row += [_ret(r, c, f"{c}_return_paper" in t4), _v(r, c, "fall_rate"), _v(r, c, "real_speed"),
                    _v(r, c, "mean_vx"), fmt(r[f"{c}_seeds"]), fmt(r[f"{c}_sanity"])]
        row.append(f"{fmt(r['proposed_over_hybrid'])} / {fmt(r['proposed_over_hybrid_paper'])}")
        rows.append(row)
    text = "Table IV, dash on flat ground: mean episode return (ours / paper's)\n\n" + md_table(header, rows)
    if metrics is not None:
        text += "\nTable IV per seed\n\n" + seeds_markdown(seeds4(metrics), T4_KEYS)
        text += _footnotes(metrics, "dash", [("flat", c) for c in controllers])
    return text + "\n" + CI_NOTE + "\n"


def write_table(t: pd.DataFrame, md: str, stem: Path, seeds: pd.DataFrame | None = None,
                provenance: str = "") -> None:
    """stem.csv, stem.md (with the provenance line under it) and (with seeds) stem_seeds.csv."""
    t.to_csv(stem.with_suffix(".csv"), na_rep="n/a")
    stem.with_suffix(".md").write_text(md + (f"\n{provenance}\n" if provenance else ""))
    if seeds is not None:
        seeds.to_csv(stem.with_name(stem.name + "_seeds.csv"), index=False, na_rep="n/a")
