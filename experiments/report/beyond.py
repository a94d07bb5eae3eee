"""Beyond the paper: the settings that test the physics, not the method (plan.Setting
``table=False``, e.g. the dash on μ 0.8 at the toe), each cell in each engine beside the same
cell under the answer setting (the physics it departs from): return ± 95% interval, fall rate,
real speed, fastest joint p99 (MuJoCo's integrated speed where it was recorded, else the
clamped one) and, per setting and engine, proposed / hybrid."""

from __future__ import annotations

from pathlib import Path

from experiments import plan

from . import marks
from .evidence import ENGINE_LABEL
from .runs import engine_view, load_metrics, seed_table
from .stats import t_interval
from .text import fmt, fmt_ci, md_table

JOINT_KEYS = ("joint_speed_unclamped_p99_rad_s", "joint_speed_p99_rad_s")


def _mean(st, key: str) -> float | None:
    if key not in st or not st[key].notna().any():
        return None
    return float(st[key].mean())


def beyond_rows(runs_root: Path) -> list[dict]:
    """One dict per (setting, engine, cell) of every non-table setting and, for the same
    cells, of the answer setting: setting, engine, cell, mean_return, half (95% interval),
    mark, fall_rate, real_speed_m_s, joint_p99, seeds, ratio (proposed / hybrid there)."""
    answer = plan.answer_setting()
    beyond = [n for n, st in plan.SETTINGS.items() if not st.table]
    if not beyond:
        return []
    cells = sorted({c for n in beyond for c in plan.SETTINGS[n].cells or ()})
    rows = []
    for name in [answer, *beyond]:
        st = plan.SETTINGS[name]
        m = load_metrics(runs_root, name)
        for engine in st.engines:
            view = engine_view(m, engine)
            found = {}
            for task, terrain, ctrl in cells:
                s = seed_table(view, task, terrain, ctrl)
                if s.empty or "mean_return" not in s:
                    continue
                iv = t_interval(s["mean_return"])
                joint = next((v for v in (_mean(s, k) for k in JOINT_KEYS) if v is not None), None)
                found[ctrl] = {"setting": name, "engine": engine, "cell": f"{task}/{terrain}/{ctrl}",
                               "mean_return": iv.mean, "half": iv.half if iv.has_interval else None,
                               "mark": marks.mark(s), "fall_rate": _mean(s, "fall_rate"),
                               "real_speed_m_s": _mean(s, "real_speed_m_s"), "joint_p99": joint,
                               "seeds": sorted(int(u) for u in s.unit)}
            p, h = found.get("proposed"), found.get("hybrid")
            ratio = p["mean_return"] / h["mean_return"] if p and h and h["mean_return"] else None
            rows += [{**r, "ratio": ratio} for r in found.values()]
    return rows


def beyond_markdown(rows: list[dict]) -> str:
    """The "Beyond the paper" table; '' when no such setting has an evaluation."""
    if not rows or not any(not plan.SETTINGS[r["setting"]].table for r in rows):
        return ""
    body = []
    for r in rows:
        ret = (fmt_ci(r["mean_return"], r["half"], 2) if r["half"] is not None else fmt(r["mean_return"], 2)) + r["mark"]
        body.append([f"`{r['setting']}`", ENGINE_LABEL.get(r["engine"], r["engine"]), r["cell"], ret,
                     fmt(r["fall_rate"], 2), fmt(r["real_speed_m_s"], 2), fmt(r["joint_p99"], 1),
                     ", ".join(map(str, r["seeds"])),
                     fmt(r["ratio"], 2) if r["ratio"] is not None and r["cell"].endswith("/proposed") else ""])
    return md_table(["setting", "evaluated in", "cell", "return", "fall rate", "real speed [m/s]",
                     "fastest joint p99 [rad/s]", "seeds", "proposed / hybrid"], body)
