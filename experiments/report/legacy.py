"""The legacy one-seed numbers beside today's, with the cause of each difference.

The numbers come from the run files (``--legacy`` results/runs_legacy and ``--runs``), so the
table cannot go stale; only the causes are written by hand, here, because no run file holds
them. The table is written into the hand-written STATUS.md between two marker lines, so it
stays where its history is told.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from . import marks
from .runs import seed_table
from .text import NOT_RUN, fmt, md_table, run_label

BEGIN = "<!-- legacy-table:begin (made by experiments.report; edit experiments/report/legacy.py) -->"
END = "<!-- legacy-table:end -->"

# Why today's number differs from the legacy one, per (task, terrain, controller). The legacy
# runs differ from today's in two things at once, the physics (ideal motors, PyBullet's friction
# cone, 5 ms step) and the PPO recipe (legged_gym's): a cause is named only where a probe or a
# controller without a policy separates the two.
CAUSES = {
    ("velocity", "flat", "proposed"): "little: both walk",
    ("velocity", "flat", "hybrid"): "the recipe, or the physics: not separated (one legacy seed)",
    ("velocity", "flat", "joint_pd"): "the recipe, or the physics: not separated (one seed each)",
    ("velocity", "uneven", "proposed"): "the recipe: legged_gym's std grew to 2.0 and the policy never walked",
    ("velocity", "uneven", "hybrid"): "likely the recipe, as for the proposed policy (not separated from the physics)",
    ("velocity", "flat", "mpc"): "the physics (motor curve, pyramid friction, 2.5 ms): the MPC has no recipe",
    ("velocity", "uneven", "mpc"): "the physics: the MPC falls more on the motor curve",
    ("dash", "flat", "proposed"): "the exploit: cone friction, 5 ms contacts, 100 rad/s clamp, ideal motors",
    ("dash", "flat", "hybrid"): "the exploit, as for the proposed dash policy; both still break the 4 m/s bound",
    ("dash", "flat", "position_only"): "the recipe, or the physics: not separated (one seed each); "
                                       "it now dashes as fast as the mixes",
}


def _of_cell(metrics: pd.DataFrame, cell: tuple[str, str, str]) -> tuple[pd.DataFrame, str]:
    """(the rows the comparison uses, which ones): seed 1 of a trained cell (named by the table's
    preamble, so ''); every evaluation seed of the MPC, which has no training seed."""
    st = seed_table(metrics, *cell)
    if st.empty:
        return st, ""
    if st["unit_kind"].iloc[0] == "eval seed":
        return st, (f"mean of {len(st)} eval seeds" if len(st) > 1 else f"eval seed {int(st['unit'].iloc[0])}")
    return st[st["unit"] == 1], ""


def _summary(st: pd.DataFrame, which: str) -> str:
    """'56.73 (vx 0.95 m/s, 1.6% falls)', with the mark where the rows break a bound; several
    rows (the MPC's eval seeds): their mean, and the range of their returns."""
    if st.empty:
        return NOT_RUN
    ret = st["mean_return"].mean()
    vx = st["mean_vx"].mean() if "mean_vx" in st else float("nan")
    falls = 100.0 * st["fall_rate"].mean()
    tail = f"; {which}" if which else ""
    if len(st) > 1:
        tail += f", {fmt(st['mean_return'].min(), 2)}-{fmt(st['mean_return'].max(), 2)}"
    return f"{fmt(ret, 2)}{marks.mark(st)} (vx {fmt(vx, 2)} m/s, {falls:.1f}% falls{tail})"


def legacy_table(legacy: pd.DataFrame, now: pd.DataFrame) -> pd.DataFrame:
    """One row per cell of CAUSES: cell, legacy, now, cause (the summaries as strings).

    legacy, now: load_metrics frames; the plain protocol only."""
    rows = []
    for cell, cause in CAUSES.items():
        old, old_which = _of_cell(legacy, cell)
        new, new_which = _of_cell(now, cell)
        rows.append({"cell": run_label(*cell), "legacy": _summary(old, old_which),
                     "now": _summary(new, new_which), "cause": cause if not (old.empty or new.empty) else "—"})
    return pd.DataFrame(rows)


def legacy_markdown(df: pd.DataFrame) -> str:
    header = ["cell", "legacy return (mean vx, falls)", "now return (mean vx, falls)", "cause of the difference"]
    return md_table(header, [[r.cell, r.legacy, r.now, r.cause] for r in df.itertuples()])


def write_into(status: Path, markdown: str) -> bool:
    """Replace what lies between BEGIN and END in ``status`` by ``markdown``; False (and the
    file untouched) where the file or a marker is missing."""
    if not status.is_file():
        return False
    text = status.read_text()
    i, j = text.find(BEGIN), text.find(END)
    if i < 0 or j < i:
        return False
    status.write_text(text[: i + len(BEGIN)] + "\n" + markdown + text[j:])
    return True
