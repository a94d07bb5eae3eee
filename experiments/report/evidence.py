"""The paper's claims under each evidence set, and the robust verdict.

An evidence set is one setting of experiments/plan.py's SETTINGS that makes verdicts
(``table=True``), read in one engine (``verdict_engines``): (a) the tables (PyBullet,
a1_motor) in PyBullet, (b) motor_physics in MuJoCo, (c) the same policies in PyBullet. Each set is
a metrics frame shaped as load_metrics's (runs.engine_view), so claims.py's rules decide every
verdict unchanged: no rule is tuned to a setting.

The robust verdict is the answer setting's (plan.Setting.answer): the word its engines agree on,
or "depends on the engine" naming what each says; beside it, whether the tables' idealised motor
said the same.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from experiments import plan

from . import claims as C
from . import marks
from .runs import engine_view, load_all_traces, load_metrics, load_weights, seed_table
from .summary import short_verdict, verdict_word
from .text import md_table
from .weights import final_weights

ENGINE_LABEL = {"pybullet": "PyBullet", "mujoco": "MuJoCo"}


@dataclass(frozen=True)
class EvidenceSet:
    key: str       # (a), (b), ... in SETTINGS order
    setting: str
    engine: str

    @property
    def label(self) -> str:
        return f"({self.key}) {self.setting} in {ENGINE_LABEL.get(self.engine, self.engine)}"


def evidence_sets() -> list[EvidenceSet]:
    """Every (setting, engine) that gives a verdict column, in SETTINGS order."""
    pairs = [(name, e) for name, st in plan.SETTINGS.items() if st.table for e in st.verdict_engines]
    return [EvidenceSet(chr(ord("a") + i), name, e) for i, (name, e) in enumerate(pairs)]


def view(runs_root: Path, ev: EvidenceSet):
    """One evidence set's evaluations as a protocol metrics frame (runs.engine_view)."""
    return engine_view(load_metrics(runs_root, None if ev.setting == "tables" else ev.setting), ev.engine)


def claims_of(runs_root: Path, ev: EvidenceSet) -> list[tuple[int, str, str, str]]:
    """(number, title, verdict, text) of the five claims on one evidence set's evaluations."""
    st = plan.SETTINGS[ev.setting]
    setting = None if ev.setting == "tables" else ev.setting
    metrics = view(runs_root, ev)
    fw = final_weights(load_weights(runs_root, setting))
    tag = "none" if ev.engine == st.engine else f"none_{ev.engine}"
    traces = load_all_traces(runs_root, "dash", "flat", "proposed", tag, setting)
    v4, t4, _ = C.claim_contact(traces, marks.mark(seed_table(metrics, "dash", "flat", "proposed")))
    found = [C.claim_mpc_best(metrics), C.claim_proposed_beats_hybrid(metrics), C.claim_w_tau(fw, metrics),
             (v4, t4), C.claim_no_torque(metrics)]
    return [(i + 1, C.CLAIM_TITLES[i], v, t) for i, (v, t) in enumerate(found)]


def robust(verdicts: dict[str, str]) -> str:
    """The robust verdict from one setting's verdicts by engine label: their word where they
    agree ('not measured' where any is), else 'depends on the engine (MuJoCo: x; PyBullet: y)'."""
    words = {e: verdict_word(v) for e, v in verdicts.items()}
    if "not measured" in words.values():
        return "not measured"
    if len(set(words.values())) == 1:
        word = next(iter(words.values()))
        partial = word == "supported" and any(C.ONLY_WHERE_MEASURED in v for v in verdicts.values())
        return f"{word} ({C.ONLY_WHERE_MEASURED})" if partial else word
    return "depends on the engine (" + "; ".join(f"{e}: {short_verdict(v)}" for e, v in verdicts.items()) + ")"


def answer(by_set: dict[EvidenceSet, list[tuple]]) -> list[tuple[int, str, str, str]]:
    """(number, title, robust verdict, what the tables said) per claim: the answer setting's
    engines' verdicts combined by ``robust``, and 'same' or 'differs: <tables' verdict>'."""
    name = plan.answer_setting()
    mine = [ev for ev in by_set if ev.setting == name]
    tables = [ev for ev in by_set if ev.setting == "tables"]
    out = []
    for i, title in enumerate(C.CLAIM_TITLES):
        r = robust({ENGINE_LABEL.get(ev.engine, ev.engine): by_set[ev][i][2] for ev in mine})
        t = verdict_word(by_set[tables[0]][i][2]) if tables else "not measured"
        same = "n/a" if "not measured" in (r, t) else ("same" if t == verdict_word(r) else f"differs ({t})")
        out.append((i + 1, title, r, same))
    return out


def evidence_markdown(by_set: dict[EvidenceSet, list[tuple]], robust_rows: list[tuple]) -> str:
    """The claims table of the verdicts: one column per evidence set, the robust verdict and
    whether the tables' idealised motor said the same."""
    sets = list(by_set)
    rows = [[str(num), title, *[short_verdict(by_set[ev][num - 1][2]) for ev in sets],
             f"**{r}**" + (" (from training: one verdict, not two engines)" if num in C.FROM_TRAINING else ""), same]
            for num, title, r, same in robust_rows]
    return md_table(["#", "claim", *[ev.label for ev in sets], "robust", "the idealised motor"], rows)


def robust_sentence(robust_rows: list[tuple], progress: str) -> str:
    """The answer in one sentence: what the robust verdicts say, then how much of the answer
    setting's plan they rest on (``progress``)."""
    from .summary import verdict_sentence

    name = plan.answer_setting()
    if all(r == "not measured" for _, _, r, _ in robust_rows):
        return f"Under the A1's motor physics in both engines ({name}): no claim is measured yet, with {progress}."
    s = verdict_sentence(robust_rows).rstrip(".")
    return f"Under the A1's motor physics in both engines ({name}): {s[0].lower()}{s[1:]}, with {progress}."
