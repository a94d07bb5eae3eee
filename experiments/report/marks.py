"""Physics sanity marks: a '†' on every table cell whose policy breaks a bound of
a1_softmix.sanity.BOUNDS in some seed, with a footnote naming the bound and its value.

An old metrics.json without sanity figures shows '—' and is never marked."""

from __future__ import annotations

import pandas as pd

from .runs import BOUNDS
from .text import MISSING, fmt

MARK = "†"


def broken_by_seed(st: pd.DataFrame) -> dict[int, list[str]]:
    """{seed: broken bound names} of one cell's seed table (seeds that broke none left out)."""
    if st.empty:
        return {}
    return {int(r["unit"]): list(r["sanity_broken"]) for r in st.to_dict("records") if r["sanity_broken"]}


def is_marked(sanity: object) -> bool:
    """Whether a cell's sanity column (sanity_cell) names a broken bound."""
    return isinstance(sanity, str) and sanity not in ("ok", MISSING, "not run", "")


def mark(st: pd.DataFrame) -> str:
    return MARK if broken_by_seed(st) else ""


def _unit(st: pd.DataFrame, unit: int) -> str:
    kind = st["unit_kind"].iloc[0] if len(st) else "seed"
    return f"{kind} {unit}"


def broken_text(st: pd.DataFrame) -> str:
    """'seed 1: real_speed_m_s 10.80 > 4; ...' for each seed and broken bound of one cell."""
    parts = []
    rows = st.set_index("unit") if len(st) else st
    for unit, names in broken_by_seed(st).items():
        for k in names:
            v = rows.loc[unit].get(k, float("nan"))
            parts.append(f"{_unit(st, unit)}: {k} {fmt(v)} > {fmt(float(BOUNDS.get(k, float('nan'))))}")
    return "; ".join(parts)


def sanity_cell(st: pd.DataFrame) -> str:
    """The sanity column of a cell: '—' (no seed has figures), 'ok', or what broke."""
    if st.empty or not st["has_sanity"].any():
        return MISSING
    return broken_text(st) or "ok"


def footnote(label: str, st: pd.DataFrame) -> str | None:
    text = broken_text(st)
    return f"{MARK} {label}: {text}" if text else None


def footnotes_markdown(notes: list[str]) -> str:
    if not notes:
        return ""
    bounds = ", ".join(f"{k} <= {v:g}" for k, v in BOUNDS.items())
    return ("\n" + "\n".join(f"- {n}" for n in notes)
            + f"\n\n{MARK} the policy breaks a physics sanity bound of a1_softmix.sanity ({bounds}):"
            " its numbers do not describe a gait a real A1 could run.\n")
