"""results/open_questions.md: the paper's open questions and the weight granularity (issue 41),
from the run files of plan.VARIANTS and their references (plan.REFERENCES, the setting's own
cells), each evaluated on the protocol in every engine of plan.OPEN_SETTING.

Per question a table (return ± 95% interval over seeds, fall rate, real speed, fastest joint
p99, the sanity flags, seeds; for the network size and the fourth controller also the PPO
iterations to 90% of the final training reward), the paper's sentence it answers, and one sentence of answer: each arm against its
reference by the claims' rule (a Welch t interval of the return difference in the training
engine: better or worse where it excludes 0, else "unclear at <n> seeds").
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from experiments import plan

from .beyond import JOINT_KEYS
from .evidence import ENGINE_LABEL
from .runs import _read_csv, sanity_of
from .stats import interval_verdict, t_interval, welch_interval
from .text import fmt, fmt_ci, md_table



def _arms(question: str) -> list[tuple[str, tuple, str]]:
    """(label, cell, run name) of a question's references, then its variants' cells."""
    st = plan.SETTINGS[plan.OPEN_SETTING]
    out = [("reference (the paper's widths, three controllers)", c, st.run_name(*c))
           for c in plan.REFERENCES[question]]
    if question == "size":  # the four-controller widths' reference: the fourth_controller arm's mix
        four = next(v for v in plan.VARIANTS if v.question == "fourth_controller")
        out += [("reference (the paper's widths, four controllers)", c, four.run_name(*c))
                for c in four.cells if c[:2] == plan.UNEVEN]
    out += [(v.label, c, v.run_name(*c)) for v in plan.VARIANTS if v.question == question for c in v.cells]
    return out


def _seeds(run: Path) -> list[int]:
    """The seed numbers of a run's seed<N> folders, in numeric order."""
    return sorted(int(d.name[4:]) for d in run.glob("seed*") if d.name[4:].isdigit()) if run.is_dir() else []


def iterations_to_90(training: pd.DataFrame | None) -> int | None:
    """The first PPO iteration whose logged mean reward (training.csv: the stochastic policy's
    episodes in training, not the protocol's return) reaches 90% of the final one (the mean of
    the last 100 iterations); None without 100 rows, or where the final reward is not positive
    (90% of it would lie above it)."""
    if training is None or "mean_reward" not in training or len(training) < 100:
        return None
    r = pd.to_numeric(training["mean_reward"], errors="coerce")
    final = float(r.tail(100).mean())
    hit = np.nonzero((r >= 0.9 * final).to_numpy())[0] if final > 0 else []
    return int(training["iteration"].iloc[hit[0]]) if len(hit) and "iteration" in training else None


def arm_rows(runs_root: Path, question: str) -> list[dict]:
    """One dict per (arm, cell, engine) with its seeds' figures (see the module docstring)."""
    st = plan.SETTINGS[plan.OPEN_SETTING]
    rows = []
    for label, cell, name in _arms(question):
        run = Path(runs_root) / name
        seeds = [s for s in _seeds(run) if s in plan.OPEN_SEEDS["paper"]]  # the references' seeds 4-5 too: no
        for engine in st.engines:
            tag = "none" if engine == st.engine else f"none_{engine}"
            per = {}
            for s in seeds:
                f = run / f"seed{s}" / "eval" / tag / "metrics.json"
                if f.is_file():
                    per[s] = json.loads(f.read_text())
            its = [iterations_to_90(_read_csv(run / f"seed{s}" / "training.csv")) for s in per]
            rows.append({"question": question, "arm": label, "cell": "/".join(cell), "engine": engine,
                         "returns": [float(m["mean_return"]) for m in per.values()],
                         "fall_rate": _mean([m.get("fall_rate") for m in per.values()]),
                         "real_speed_m_s": _mean([m.get("real_speed_m_s") for m in per.values()]),
                         "joint_p99": _mean([next((m[k] for k in JOINT_KEYS if m.get(k) is not None), None)
                                             for m in per.values()]),
                         "sanity": sorted({b for m in per.values() for b in sanity_of(m)[1]}),
                         "seeds": list(per), "iterations_to_90": _mean([i for i in its if i is not None])})
    return rows


def _mean(values) -> float | None:
    v = [float(x) for x in values if x is not None]
    return float(np.mean(v)) if v else None


def answer(rows: list[dict]) -> str:
    """One sentence: each arm against the reference of its cell in the training engine."""
    st = plan.SETTINGS[plan.OPEN_SETTING]
    mine = [r for r in rows if r["engine"] == st.engine]
    def task_terrain(r):  # an arm is compared with the reference on its task and terrain
        return tuple(r["cell"].split("/")[:2])

    def is_ref(r):
        return r["arm"].startswith("reference")

    # An arm's reference: the one of its own controllers on its cell (the four-controller widths
    # against the four-controller paper width), else its task and terrain's first (three controllers).
    by_cell, by_ground = {}, {}
    for r in filter(is_ref, mine):
        by_cell.setdefault(r["cell"], r)
        by_ground.setdefault(task_terrain(r), r)
    parts = []
    for r in mine:
        ref = by_cell.get(r["cell"]) or by_ground.get(task_terrain(r))
        if is_ref(r) or ref is None:
            continue
        if not r["returns"] or not ref["returns"]:
            parts.append(f"{r['arm']} on {r['cell']}: not measured")
            continue
        iv = welch_interval(r["returns"], ref["returns"])
        word = {"supported": "better", "not supported": "worse"}.get(interval_verdict(iv, 0.0), None) if iv.has_interval else None
        diff = float(np.mean(r["returns"]) - np.mean(ref["returns"]))
        n = min(len(r["returns"]), len(ref["returns"]))
        parts.append(f"{r['arm']} on {r['cell']}: {word or f'unclear at {n} seed' + ('s' if n != 1 else '')}"
                     f" ({diff:+.2f}" + (f" [{iv.lo:+.2f}, {iv.hi:+.2f}]" if iv.has_interval else "") + ")")
    return "; ".join(parts) + "." if parts else "nothing measured yet."


# the questions about trainability ("harder to train"): their tables show how fast each arm learns
LEARNING_SPEED = ("size", "fourth_controller")
SPEED_HEADER = "PPO iterations to 90% of the final training reward (seed mean)"


def question_markdown(question: str, rows: list[dict]) -> str:
    speed = question in LEARNING_SPEED
    body = []
    for r in rows:
        iv = t_interval(r["returns"])
        ret = (fmt_ci(iv.mean, iv.half, 2) if iv.has_interval else fmt(iv.mean, 2)) if iv.n else "not run"
        body.append([r["arm"], r["cell"], ENGINE_LABEL.get(r["engine"], r["engine"]),
                     ret + ("†" if r["sanity"] else ""), fmt(r["fall_rate"], 2), fmt(r["real_speed_m_s"], 2),
                     fmt(r["joint_p99"], 1), ", ".join(r["sanity"]) or "—", ", ".join(map(str, r["seeds"])) or "—",
                     *([fmt(r["iterations_to_90"], 0)] if speed else [])])
    return md_table(["arm", "cell", "evaluated in", "return", "fall rate", "real speed [m/s]",
                     "fastest joint p99 [rad/s]", "sanity bounds broken", "seeds",
                     *([SPEED_HEADER] if speed else [])], body)


GRANULARITY_FIGURE = "fig_weights_per_leg.png"


def granularity_figure(runs_root: Path, path: Path) -> bool:
    """The per-leg torque weight of each granularity arm's dash policies: over training (all
    seeds' weights.csv) and at evaluation against each foot's contact (its lowest seed's
    traces in the training engine)."""
    from . import figures as F

    st = plan.SETTINGS[plan.OPEN_SETTING]
    weights, traces = {}, {}
    for v in (v for v in plan.VARIANTS if v.question == "granularity"):
        run = Path(runs_root) / v.run_name(*plan.DASH, "proposed")
        seeds = [run / f"seed{s}" for s in _seeds(run) if (run / f"seed{s}" / "summary.json").is_file()]
        frames = [f for f in (_read_csv(s / "weights.csv") for s in seeds) if f is not None]
        weights[v.label] = pd.concat(frames, ignore_index=True) if frames else None
        ev = "eval/none"  # the training engine's own protocol evaluation; collect gzips the traces
        traces[v.label] = next((t for s in seeds for name in ("traces.csv", "traces.csv.gz")
                                if (t := _read_csv(s / ev / name)) is not None), None)
    return F.plot_weights_per_leg(weights, traces, path)


def trained(runs_root: Path, scale: str = "paper") -> tuple[int, int]:
    """(finished, planned) open-question trainings at ``scale`` (plan.open_trainings)."""
    planned = plan.open_trainings(scale)
    done = sum((Path(runs_root) / v.run_name(*c) / f"seed{s}" / "summary.json").is_file() for v, c, s in planned)
    return done, len(planned)


TITLES = {"granularity": "Weight granularity: one pair per robot, per leg or per joint",
          "fourth_controller": "A fourth low-level controller: foot-force control",
          "size": "Network size against the number of controllers",
          "depth": "Depth per controller: a head per controller group"}


def write_open_questions(runs_root: Path, out: Path, command: str) -> str:
    """results/open_questions.md."""
    st = plan.SETTINGS[plan.OPEN_SETTING]
    n = sum(len(v.cells) * len(v.seeds["paper"]) for v in plan.VARIANTS)
    lines = ["# The paper's open questions", "",
             f"Made by `{command}` from the run files only. Every arm is trained at paper scale under"
             f" `{st.name}` ({st.about}), {len(plan.OPEN_SEEDS['paper'])} seeds ({n} trainings: experiments/plan.py"
             " VARIANTS, `make reproduce SETTINGS=open_questions`), beside that setting's own cells as the reference,"
             f" and evaluated on the protocol in {' and '.join(ENGINE_LABEL[e] for e in st.engines)}. An answer compares"
             f" each arm with its reference in {ENGINE_LABEL[st.engine]} by a 95% Welch interval of the return"
             " difference, the claims' rule; where it straddles 0 the answer is unclear at that many seeds."
             " † breaks a physics sanity bound (docs/physics-audit.md).", ""]
    for q in plan.QUESTIONS:
        rows = arm_rows(runs_root, q)
        lines += [f"## {TITLES[q]}", "", f"The question: {plan.QUESTIONS[q]}", "",
                  question_markdown(q, rows), f"**Answer.** {answer(rows)}", ""]
        if q == "granularity" and granularity_figure(runs_root, out / GRANULARITY_FIGURE):
            lines += [f"![the torque weight per leg, over training and against foot contact]({GRANULARITY_FIGURE})", ""]
    text = "\n".join(lines).rstrip("\n") + "\n"
    (out / "open_questions.md").write_text(text)
    return text
