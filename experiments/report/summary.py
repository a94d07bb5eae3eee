"""The first screen of results/README.md: a one-sentence verdict, the claims table, and Tables
III and IV narrow enough to read at a glance (one row per cell; per-seed rows, sanity lists and
commits stay in the linked table files). One function per table, so a new table (a second
engine's, say) is one more function and one more line in readme.write_readme."""

from __future__ import annotations

import pandas as pd

from . import claims as C
from . import marks
from .runs import TERRAINS, seed_table
from .stats import t_interval
from .tables import PAPER_T3, PAPER_T4, T3_CONTROLLERS, T4_CONTROLLERS
from .text import fmt, fmt_ci, md_table

NUMBER_WORDS = ("none", "one", "two", "three", "four", "five")

# What the paper shows for each claim (CLAIM_TITLES' order); its numbers come from PAPER_T3/PAPER_T4.
PAPER_EVIDENCE = (
    "Table III: MPC {f[mpc]} / {u[mpc]} above proposed {f[proposed]} / {u[proposed]} and hybrid "
    "{f[hybrid]} / {u[hybrid]} (flat / uneven)",
    "Tables III-IV: proposed above hybrid on flat ({f[proposed]} vs {f[hybrid]}), uneven ({u[proposed]} vs "
    "{u[hybrid]}) and the dash ({d[proposed]} vs {d[hybrid]})",
    "Fig. 4: velocity policies' w_tau close to 0, the dash policy's non-trivial (curves, one seed)",
    "Fig. 5: one dash agent's torque weight high while its feet touch the ground (one trace)",
    "Fig. 6: without the torque command, lower dash speed and shorter air time (one policy)",
)


def _count(n: int) -> str:
    return NUMBER_WORDS[n] if n < len(NUMBER_WORDS) else str(n)


DEPENDS = "depends on the engine"  # a robust verdict whose two engines disagree (evidence.robust)


def _by_engine(verdict: str) -> str:
    """'depends on the engine (MuJoCo: x (..); PyBullet: y)' → 'x in MuJoCo, y in PyBullet'."""
    inner = verdict[len(DEPENDS) + 2:-1]
    return ", ".join(f"{verdict_word(v)} in {e}" for e, v in (part.split(": ", 1) for part in inner.split("; ")))


def verdict_word(verdict: str) -> str:
    """'supported', 'not supported', 'unclear', 'not measured' or 'depends on the engine':
    the first words of a verdict."""
    for w in ("not supported", "not measured", "supported", "unclear", DEPENDS):
        if verdict.startswith(w):
            return w
    return verdict


def short_verdict(verdict: str) -> str:
    """A verdict as the claims table shows it: its word, and for 'unclear' which way the means point."""
    word = verdict_word(verdict)
    if word == "supported" and C.ONLY_WHERE_MEASURED in verdict:
        return f"supported ({C.ONLY_WHERE_MEASURED})"  # some of its cells were not run: say so
    if word == DEPENDS:
        return verdict  # which engine says what is the point of it
    if word != "unclear":
        return word
    for long, short in (("the means agree with the paper", "the means agree"),
                        ("the means go against the paper", "the means go against")):
        if long in verdict:
            return f"unclear ({short})"
    if "partly agree" in verdict:
        n = verdict.split("partly agree with the paper (")[1].split(" comparisons")[0]
        return f"unclear (the means agree in {n})"
    return "unclear"


def verdict_sentence(claims: list[tuple]) -> str:
    """One sentence: does the reproduction confirm the paper? From the claims' verdicts.

    claims: (number, title, verdict, ...) tuples."""
    groups = {w: [c[0] for c in claims if verdict_word(c[2]) == w]
              for w in ("supported", "not supported", "unclear", "not measured", DEPENDS)}
    split = {c[0]: _by_engine(c[2]) for c in claims if verdict_word(c[2]) == DEPENDS}
    n = len(claims)
    lead = ("The reproduction confirms the paper" if len(groups["supported"]) == n else
            "The reproduction does not confirm the paper" if not groups["supported"] else
            "The reproduction confirms the paper in part")

    def nums(k: str) -> str:
        return f" (claim{'s' if len(groups[k]) > 1 else ''} {', '.join(map(str, groups[k]))})" if groups[k] else ""

    parts = [f"support {_count(len(groups['supported']))}{nums('supported')}",
             f"contradict {_count(len(groups['not supported']))}{nums('not supported')}",
             f"leave {_count(len(groups['unclear']))} unclear{nums('unclear')}"]
    if groups["not measured"]:
        parts.append(f"have not measured {_count(len(groups['not measured']))}{nums('not measured')}")
    if split:  # a robust verdict the engines disagree on: say which engine says what
        parts.append(f"find {_count(len(split))} engine-dependent ("
                     + "; ".join(f"claim {n}: {w}" for n, w in split.items()) + ")")
    return f"{lead}: of its {_count(n)} claims our runs " + ", ".join(parts[:-1]) + " and " + parts[-1] + "."


def _mean(metrics: pd.DataFrame, task: str, terrain: str, controller: str, key: str = "mean_return",
          protocol: str = "none", seeds=None) -> tuple[str, bool]:
    """(the seed mean as text, whether the cell is marked †); 'not run' without seeds."""
    st = seed_table(metrics, task, terrain, controller, protocol)
    if seeds is not None and len(st):
        st = st[st.unit.isin(seeds)]
    if st.empty or key not in st or not st[key].notna().any():
        return "not run", False
    return fmt(float(st[key].mean()), 2 if key == "mean_return" else 3), bool(marks.mark(st))


def _q(metrics, *cell) -> str:
    v, marked = _mean(metrics, *cell)
    return v + (marks.MARK if marked else "")


def _diff(metrics, task: str, terrain: str, a: str, b: str) -> str:
    va, vb = (seed_table(metrics, task, terrain, c) for c in (a, b))
    if va.empty or vb.empty:
        return "not run"
    mark = marks.MARK if marks.mark(va) or marks.mark(vb) else ""
    return f"{va.mean_return.mean() - vb.mean_return.mean():+.2f}{mark}"


def claims_ours(metrics: pd.DataFrame, fw: pd.DataFrame, contact: dict | None) -> list[str]:
    """The 'ours' column of the claims table: each claim's figures as seed means (the intervals
    and comparisons: claims.md)."""
    one = [", ".join(f"{'MPC' if c == 'mpc' else c} {_q(metrics, 'velocity', t, c)}" for c in ("mpc", "proposed", "hybrid"))
           + f" ({t})" for t in TERRAINS]
    two = ", ".join(f"{_diff(metrics, 'velocity', t, 'proposed', 'hybrid')} {t}" for t in TERRAINS)
    two += f", {_diff(metrics, 'dash', 'flat', 'proposed', 'hybrid')} dash"

    def w(task, terrain):
        v = C._final_w(fw, task, terrain)
        return (fmt(float(v.mean()), 2) + marks.mark(seed_table(metrics, task, terrain, "proposed"))) if len(v) else "not run"

    three = (f"final w_tau: velocity {w('velocity', 'flat')} flat, {w('velocity', 'uneven')} uneven; "
             f"dash {w('dash', 'flat')}")
    ratios = sorted((contact or {}).get("seed_ratios", {}).items())
    dash_mark = marks.mark(seed_table(metrics, "dash", "flat", "proposed"))
    four = ("contact / flight w_tau ratio " + ", ".join(fmt(r) for _, r in ratios)
            + f" (seed{'s' if len(ratios) > 1 else ''} {', '.join(str(s) for s, _ in ratios)}){dash_mark}"
            if ratios else "not measured")
    common = sorted(set(seed_table(metrics, "dash", "flat", "proposed").get("unit", []))
                    & set(seed_table(metrics, "dash", "flat", "proposed", "no_torque").get("unit", [])))
    if common:
        def m(key, p):
            return _mean(metrics, "dash", "flat", "proposed", key=key, protocol=p, seeds=common)[0]

        five = (f"with → without torque: mean vx {m('mean_vx', 'none')} → {m('mean_vx', 'no_torque')} m/s, air time "
                f"{m('mean_air_time', 'none')} → {m('mean_air_time', 'no_torque')} s (seed{'s' if len(common) > 1 else ''} "
                f"{', '.join(map(str, common))}){dash_mark}")
    else:
        five = "not run"
    return ["; ".join(one), "proposed − hybrid: " + two, three, four, five]


def claims_markdown(claims: list[tuple], metrics: pd.DataFrame, fw: pd.DataFrame, contact: dict | None) -> str:
    """The claims table: claim, the paper's evidence, ours, verdict."""
    fill = {"f": PAPER_T3["flat"], "u": PAPER_T3["uneven"], "d": PAPER_T4["flat"]}
    ours = claims_ours(metrics, fw, contact)
    rows = [[str(num), title, PAPER_EVIDENCE[i].format(**fill), ours[i], f"**{short_verdict(verdict)}**"]
            for i, (num, title, verdict, *_) in enumerate(claims)]
    return md_table(["#", "claim", "the paper's evidence", "ours (seed means)", "verdict"], rows)


def _cell_row(metrics, task: str, terrain: str, c: str, paper: dict | None, keys) -> list[str]:
    """One cell's row; paper None: no paper column (a pipeline check sets no number beside the paper's)."""
    st = seed_table(metrics, task, terrain, c)
    theirs = [] if paper is None else [fmt(paper[c], 2) if c in paper else "—"]
    if st.empty:
        return [terrain, "MPC" if c == "mpc" else c, "not run", *theirs, *["—"] * len(keys), "0"]
    out = []
    for key in ("mean_return", *keys):
        iv = t_interval(st[key]) if key in st else t_interval([])
        out.append(fmt_ci(iv.mean, iv.half, 2 if key == "mean_return" else 3) if iv.n else "—")
    out[0] += marks.mark(st)
    return [terrain, "MPC" if c == "mpc" else c, out[0], *theirs, *out[1:], str(len(st))]


def _set_cell(metrics, task: str, terrain: str, c: str) -> str:
    """One evidence set's figures of a cell in one table cell: return ± interval (†), fall
    rate, real speed, seeds."""
    st = seed_table(metrics, task, terrain, c)
    if st.empty or "mean_return" not in st:
        return "not run"
    iv = t_interval(st["mean_return"])
    falls = fmt(float(st["fall_rate"].mean()), 2) if "fall_rate" in st else "—"
    speed = fmt(float(st["real_speed_m_s"].mean()), 2) if "real_speed_m_s" in st and st["real_speed_m_s"].notna().any() else "—"
    return f"{fmt_ci(iv.mean, iv.half, 2)}{marks.mark(st)} · {falls} · {speed} ({len(st)})"


def _others_header(others) -> list[str]:
    return [f"{label}: return · falls · real speed (seeds)" for label, _ in others]


_T3_KEYS = ("fall_rate", "real_speed_m_s", "vx_rmse")
_T4_KEYS = ("fall_rate", "real_speed_m_s", "mean_vx")


def table3_narrow(metrics: pd.DataFrame, paper: bool = True, others=()) -> str:
    """Table III, one row per (terrain, controller): return ± interval, the paper's (with paper),
    fall rate, real speed, vx RMSE, seeds; then one column per other evidence set (``others``:
    (label, metrics view) pairs, evidence.view)."""
    rows = [_cell_row(metrics, "velocity", t, c, PAPER_T3[t] if paper else None, _T3_KEYS)
            + [_set_cell(m, "velocity", t, c) for _, m in others]
            for t in TERRAINS for c in T3_CONTROLLERS]
    return md_table(["terrain", "controller", "return (ours)", *(["paper"] if paper else []), "fall rate",
                     "real speed [m/s]", "vx RMSE [m/s]", "seeds", *_others_header(others)], rows)


def table4_narrow(metrics: pd.DataFrame, paper: bool = True, others=()) -> str:
    """Table IV (dash, flat), one row per controller that was run; ``others`` as table3_narrow's."""
    rows = [_cell_row(metrics, "dash", "flat", c, PAPER_T4["flat"] if paper else None, _T4_KEYS)
            + [_set_cell(m, "dash", "flat", c) for _, m in others]
            for c in T4_CONTROLLERS if c != "position_only" or not seed_table(metrics, "dash", "flat", c).empty]
    return md_table(["terrain", "controller", "return (ours)", *(["paper"] if paper else []), "fall rate",
                     "real speed [m/s]", "mean vx [m/s]", "seeds", *_others_header(others)], rows)


def ratios_markdown(t3: pd.DataFrame, t4: pd.DataFrame) -> str:
    """The unit-free ratios of seed means, ours / the paper's: the only figures of the paper's
    tables comparable with ours (its returns have no stated units)."""
    rows = []
    for name, t, cols in (("III", t3, ("proposed_over_mpc", "hybrid_over_proposed")),
                          ("IV", t4, ("proposed_over_hybrid",))):
        for terrain, r in t.to_dict("index").items():
            for col in cols:
                rows.append([f"Table {name}, {terrain}", col.replace("_over_", " / ").replace("mpc", "MPC"),
                             fmt(r[col]), fmt(r[col + "_paper"])])
    return md_table(["table", "ratio of returns", "ours", "paper"], rows)
