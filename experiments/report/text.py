"""Cell and table formatting shared by the tables, the claims and the README."""

from __future__ import annotations

import numpy as np

NOT_RUN = "not run"
MISSING = "—"  # a figure the run files do not have (e.g. sanity figures of an old metrics.json)


def fmt(v, digits: int = 3) -> str:
    """A table cell: strings stay, floats get `digits` decimals (none from 1000 on)."""
    if isinstance(v, str):
        return v
    if v is None or (isinstance(v, float) and not np.isfinite(v)):
        return "n/a"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return f"{v:.{digits}f}" if abs(v) < 1000 else f"{v:.0f}"


def fmt_ci(mean, half, digits: int = 3) -> str:
    """'mean ± half' (95% interval half-width), or the bare value when there is no interval."""
    s = fmt(mean, digits)
    if isinstance(mean, str) or half is None or isinstance(half, str) or not np.isfinite(half):
        return s
    return f"{s} ± {fmt(half, digits)}"


def md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def short_commit(commit: str) -> str:
    """The pages quote short hashes; runs.md, the provenance, keeps them whole."""
    return commit[:7] + ("-dirty" if commit.endswith("-dirty") else "")


def run_label(task: str, terrain: str, controller: str) -> str:
    return f"{task} / {terrain} / {controller}"
