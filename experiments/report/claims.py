"""The paper's five claims and our verdict on each, from the spread over seeds.

Each claim is a set of comparisons. A comparison with at least two seeds on each side has a
95% interval: Welch's t interval for the difference of two independent seed groups (two
policies, or a policy and the MPC's evaluation seeds), a paired t interval over seeds for the
same policies under two protocols (claim 5), a one-sample t interval against a threshold
(claims 3 and 4). It is 'supported' where the interval lies entirely on the paper's side of no
effect, 'not supported' where it lies entirely on the other side, 'unclear' otherwise. With one
seed on a side there is no interval, so the comparison is 'unclear'. Every comparison keeps the
means' order (its point outcome).

A claim is 'not supported' if any comparison is; else 'unclear' if any is, and then the verdict
says which way the means point, in how many of its comparisons; else 'supported' ('only where
measured' when some of its cells were not run).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from . import marks
from .runs import TERRAINS, seed_table
from .stats import Interval, interval_verdict, paired_interval, t_interval, welch_interval
from .text import fmt, fmt_ci
from .traces import contact_vs_flight
from .weights import W_TAU

CLAIM_TITLES = (
    "MPC is best on velocity tracking",
    "proposed beats hybrid (velocity flat, uneven, dash)",
    "velocity policies drive w_tau to about 0 while the dash policy keeps it",
    "the torque weight concentrates at ground contact",
    "removing the torque path lowers dash speed and air time",
)
# Claims whose verdict is read from the training (weights.csv), not from an evaluation: one
# policy's evaluations in two engines give them one verdict, not two that agree.
FROM_TRAINING = (3,)
# Claim thresholds (stated in claims.md next to each verdict).
W_TAU_ABOUT_ZERO = 0.1      # velocity policies: final w_tau at most this is "about 0"
W_TAU_NONTRIVIAL = 0.1      # dash policy: final w_tau at least this is "kept"
CONTACT_RATIO_MIN = 1.05    # claim 4: mean w_tau in contact / in flight at least this
ONLY_WHERE_MEASURED = "only where measured"  # the qualifier of a 'supported' with some cells not run
METHOD = ("Verdicts rest on the spread over seeds: a 95% Welch t interval for the difference of two independent"
          " seed groups (the MPC's seeds are its evaluation seeds), a paired t interval over seeds for the"
          " torque ablation of the same policies, a one-sample t interval against claim 3's and claim 4's"
          " thresholds. 'supported': the interval excludes no effect on the paper's side (claims 3 and 4: lies"
          " beyond the threshold); 'not supported': it lies entirely on the other side (claim 4: of a ratio of 1); 'unclear': it straddles no effect, or there is no interval (one seed on"
          " a side), where the verdict says which way the means point. Claim 3's velocity half is refuted at its"
          " threshold: an interval entirely above it is 'not supported', whatever w_tau started at."
          " A claim is 'not supported' if any one of its comparisons is, 'supported' only if all are,"
          " 'unclear' otherwise."
          f" {marks.MARK}: the policy breaks a physics sanity bound (see the tables).")


@dataclass(frozen=True)
class Comparison:
    outcome: str      # 'supported', 'not supported' or 'unclear'
    one_seed: bool    # no interval (one seed on a side): outcome 'unclear'
    text: str
    point: str        # the means' order: 'supported' or 'not supported'

    @property
    def way(self) -> str:
        """Which way the evidence points: the interval's outcome where it decides, else the means' order."""
        return self.point if self.outcome == "unclear" else self.outcome


def _no_interval(point: str, text: str) -> Comparison:
    return Comparison("unclear", True, text, point)


def _point(diff: float, direction: int, null: float) -> str:
    return "supported" if direction * (diff - null) > 0 else "not supported"


def _spread(iv: Interval) -> bool:
    """An interval that can decide: two or more seeds a side and some spread between them (identical
    seeds give a zero-width t interval, which says nothing about the spread of a new seed)."""
    return iv.has_interval and iv.half > 0


def _no_spread(n_a: int, n_b: int | None = None) -> str:
    if n_b is None:
        return "one seed, no interval" if n_a < 2 else f"{n_a} seeds without spread, no interval"
    return ("one seed each" if n_a == n_b == 1 else f"{n_a} vs {n_b} seeds") + (
        ": no interval" if min(n_a, n_b) < 2 else " without spread: no interval")


def _iv_text(iv: Interval, kind: str) -> str:
    return f"95% {kind} interval [{iv.lo:+.3f}, {iv.hi:+.3f}]"


def compare_groups(a, b, name: str, direction: int = +1, null: float = 0.0) -> Comparison | None:
    """mean(a) - mean(b) against `null` (Welch); None if a side has no value."""
    a, b = np.asarray(list(a), float), np.asarray(list(b), float)
    a, b = a[np.isfinite(a)], b[np.isfinite(b)]
    if not len(a) or not len(b):
        return None
    iv = welch_interval(a, b)
    if _spread(iv):
        out = interval_verdict(iv, null, direction)
        return Comparison(out, False, f"{name} {iv.mean:+.3f}, {_iv_text(iv, 'Welch')} ({out})",
                          _point(iv.mean, direction, null))
    return _no_interval(_point(iv.mean, direction, null), f"{name} {iv.mean:+.3f} ({_no_spread(len(a), len(b))})")


def compare_to(values, name: str, threshold: float, direction: int,
               no_effect: float | None = None) -> Comparison | None:
    """mean(values) against a threshold (one-sample t); direction +1: the paper says above.

    no_effect: where a threshold with a margin is refuted (claim 4's ratio: 1.0); default the threshold.
    Which way the means point is read against no effect: a ratio of 1.03 points the paper's way
    without reaching its margin."""
    iv = t_interval(values)
    if not iv.n:
        return None
    rel = "above" if direction > 0 else "below"
    way = _point(iv.mean, direction, threshold if no_effect is None else no_effect)
    if _spread(iv):
        out = interval_verdict(iv, threshold, direction, no_effect)
        refuted = "" if no_effect is None else f", refuted {'below' if direction > 0 else 'above'} {no_effect:g}"
        return Comparison(out, False, f"{name} {rel} {threshold:g}{refuted}: 95% t interval "
                                      f"[{iv.lo:.3f}, {iv.hi:.3f}] ({out})", way)
    return _no_interval(way, f"{name} {rel} {threshold:g}: {_no_spread(iv.n)}")


def compare_paired(a: dict, b: dict, name: str, direction: int = +1) -> Comparison | None:
    common = sorted(set(a) & set(b))
    if not common:
        return None
    iv = paired_interval(a, b)
    if _spread(iv):
        out = interval_verdict(iv, 0.0, direction)
        return Comparison(out, False, f"{name} {iv.mean:+.3f}, {_iv_text(iv, 'paired t')} over seeds "
                                      f"{', '.join(map(str, common))} ({out})", _point(iv.mean, direction, 0.0))
    return _no_interval(_point(iv.mean, direction, 0.0), f"{name} {iv.mean:+.3f} ({_no_spread(len(common))})")


def verdict(comps: list[Comparison | None], expected: int) -> str:
    comps = [c for c in comps if c is not None]
    if not comps:
        return "not measured"
    where = [ONLY_WHERE_MEASURED] if len(comps) < expected else []
    if any(c.outcome == "not supported" for c in comps):
        return "not supported"
    if all(c.outcome == "supported" for c in comps):
        return "supported" + (f" ({where[0]})" if where else "")
    # unclear: say why, and which way the evidence points
    why = where + (["an interval straddles no effect"] if any(c.outcome == "unclear" and not c.one_seed
                                                               for c in comps) else [])
    why += ["one seed: no interval"] if any(c.one_seed for c in comps) else []
    agree = sum(c.way == "supported" for c in comps)
    way = ("the means agree with the paper" if agree == len(comps) else
           "the means go against the paper" if agree == 0 else
           f"the means partly agree with the paper ({agree} of {len(comps)} comparisons)")
    return f"unclear ({'; '.join([*why, way])})"


def _seeds(metrics, task, terrain, controller, key, protocol="none") -> tuple[pd.Series, pd.DataFrame]:
    st = seed_table(metrics, task, terrain, controller, protocol)
    vals = st.set_index("unit")[key].dropna().astype(float) if key in st else pd.Series(dtype=float)
    return vals, st


def _quote(vals: pd.Series, st: pd.DataFrame, digits: int = 2) -> str:
    """A cell as quoted in a verdict: mean ± interval, '†' if its policy breaks a sanity bound."""
    if not len(vals):
        return "not run"
    iv = t_interval(vals)
    return fmt_ci(iv.mean, iv.half, digits) + marks.mark(st)


def _name(c: str) -> str:
    return "MPC" if c == "mpc" else c


def _compare_controllers(metrics, cases, better: str, others: tuple[str, ...], key="mean_return"):
    """For each (name, task, terrain): `better`'s seeds against each of `others`'."""
    comps, parts = [], []
    for name, task, terrain in cases:
        b, bst = _seeds(metrics, task, terrain, better, key)
        quoted = {c: _quote(*_seeds(metrics, task, terrain, c, key)) for c in others}
        text = f"{name}: return {_name(better)} {_quote(b, bst)} vs " + ", ".join(
            f"{c} {q}" for c, q in quoted.items())
        row = []
        for c in others:
            o, _ = _seeds(metrics, task, terrain, c, key)
            cmp = compare_groups(b, o, f"{_name(better)} − {c}")
            comps.append(cmp)
            row.append(cmp.text if cmp else f"{_name(better)} − {c} not measured")
        parts.append(text + " (" + "; ".join(row) + ")")
    return comps, parts


def claim_mpc_best(metrics: pd.DataFrame) -> tuple[str, str]:
    """(1) the MPC's velocity-tracking return is higher than proposed's and hybrid's on each terrain."""
    cases = [(t, "velocity", t) for t in TERRAINS]
    comps, parts = _compare_controllers(metrics, cases, "mpc", ("proposed", "hybrid"))
    for i, t in enumerate(TERRAINS):
        rmse = {c: _quote(*_seeds(metrics, "velocity", t, c, "vx_rmse"), digits=3)
                for c in ("mpc", "proposed", "hybrid")}
        parts[i] += f"; vx RMSE MPC {rmse['mpc']} m/s vs proposed {rmse['proposed']}, hybrid {rmse['hybrid']}"
    parts[-1] += " (criterion: the return, as in the paper's Table III; the RMSE is quoted, not tested)"
    return verdict(comps, 2 * len(TERRAINS)), "; ".join(parts)


def claim_proposed_beats_hybrid(metrics: pd.DataFrame) -> tuple[str, str]:
    """(2) proposed's return > hybrid's on velocity flat, velocity uneven and dash flat."""
    cases = [(f"velocity {t}", "velocity", t) for t in TERRAINS] + [("dash flat", "dash", "flat")]
    comps, parts = _compare_controllers(metrics, cases, "proposed", ("hybrid",))
    return verdict(comps, len(cases)), "; ".join(parts)


def _final_w(fw: pd.DataFrame, task: str, terrain: str) -> pd.Series:
    if fw.empty or W_TAU not in fw:
        return pd.Series(dtype=float)
    m = fw[(fw.task == task) & (fw.terrain == terrain) & (fw.controller == "proposed")]
    return m.set_index("seed")[W_TAU].dropna().astype(float)


def claim_w_tau(fw: pd.DataFrame, metrics: pd.DataFrame) -> tuple[str, str]:
    """(3) velocity policies end training with w_tau about 0; the dash policy keeps it."""
    vel = {t: _final_w(fw, "velocity", t) for t in TERRAINS}
    dash = _final_w(fw, "dash", "flat")

    def q(v: pd.Series, task: str, terrain: str) -> str:
        """The weight over seeds, '†' where the cell's policy breaks a sanity bound in evaluation."""
        iv = t_interval(v)
        return fmt_ci(iv.mean, iv.half) + marks.mark(seed_table(metrics, task, terrain, "proposed")) if iv.n else "n/a"

    ev = {k: q(_seeds(metrics, *k, "proposed", "mean_w_torque")[0], *k)
          for k in [("velocity", "flat"), ("velocity", "uneven"), ("dash", "flat")]}
    # Each half is checked where measured: a velocity run far from 0 refutes the claim
    # whether or not the dash run exists yet.
    comps = [compare_to(v, f"velocity {t}", W_TAU_ABOUT_ZERO, -1) for t, v in vel.items()]
    comps.append(compare_to(dash, "dash flat", W_TAU_NONTRIVIAL, +1))
    comps += [compare_groups(dash, v, f"dash − velocity {t}") for t, v in vel.items() if len(v)]
    text = (", ".join(f"velocity {t} {q(v, 'velocity', t)}" for t, v in vel.items())
            + f", dash flat {q(dash, 'dash', 'flat')}"
            + " (training, last 10% of weights.csv); in evaluation: "
            + ", ".join(f"{a} {b} {v}" for (a, b), v in ev.items())
            + f". Criterion: velocity <= {W_TAU_ABOUT_ZERO}, dash >= {W_TAU_NONTRIVIAL} and above the velocity ones"
            + "".join(f"; {c.text}" for c in comps if c is not None and not c.one_seed))
    return verdict(comps, 2 * len(TERRAINS) + 1), text


def claim_contact(traces, mark: str = "") -> tuple[str, str, dict | None]:
    """(4) the torque weight is higher while a foot is in contact than in flight.

    traces: one traces.csv (DataFrame, one seed) or {seed: DataFrame} of dash/flat/proposed eval/none.
    mark: that cell's sanity mark ('†' where its policy breaks a bound), said in the text."""
    if isinstance(traces, pd.DataFrame) or traces is None:
        traces = {} if traces is None or traces.empty else {0: traces}
    traces = {s: t for s, t in traces.items() if t is not None and not t.empty and "w_torque" in t}
    if not traces:
        return "not measured", "no dash/flat/proposed eval/none traces with w_torque", None
    per_seed = {s: contact_vs_flight(t, "w_torque") for s, t in traces.items()}
    for st in per_seed.values():
        st["ratio"] = st["mean_contact"] / st["mean_flight"] if st["mean_flight"] > 0 else float("nan")
    s = per_seed[min(per_seed)]
    s["seed_ratios"] = {k: v["ratio"] for k, v in per_seed.items()}  # the claims table quotes them
    ratio = s["ratio"]
    criterion = (f"criterion: ratio >= {CONTACT_RATIO_MIN} (several seeds: its 95% interval over seeds above it;"
                 " below 1, not supported) and a majority of robots")
    if len(per_seed) == 1:
        text = (f"mean w_tau over (step, leg) pairs: foot in contact {s['mean_contact']:.4f} "
                f"(n={s['n_contact']}), in flight {s['mean_flight']:.4f} (n={s['n_flight']}), "
                f"ratio {fmt(ratio)}; contact mean higher in {s['robots_contact_higher']} of "
                f"{s['robots_compared']} robots ({criterion}). "
                f"Also: correlation of w_tau with the number of feet down {fmt(s['corr_feet_down'])}; mean w_tau with "
                f"all four feet in the air {fmt(s['mean_all_feet_up'])} vs at least one down "
                f"{fmt(s['mean_some_foot_down'])}")
    else:
        text = ("contact / flight ratio of mean w_tau per seed: "
                + ", ".join(f"seed {k} {fmt(v['ratio'])}" for k, v in per_seed.items()))
    if mark:
        text += f" ({mark} these traces are of a dash policy that breaks a physics sanity bound: see the tables)"
    if not all(np.isfinite(v["mean_contact"]) and np.isfinite(v["mean_flight"]) for v in per_seed.values()):
        return "not measured", text, s
    higher = sum(v["robots_contact_higher"] for v in per_seed.values())
    compared = sum(v["robots_compared"] for v in per_seed.values())
    cmp = compare_to([v["ratio"] for v in per_seed.values()], "ratio", CONTACT_RATIO_MIN, +1, no_effect=1.0)
    if len(per_seed) > 1:
        text += f"; contact mean higher in {higher} of {compared} robots; {cmp.text} ({criterion})"
    out, point = cmp.outcome, cmp.point
    if not 2 * higher > compared:  # the majority of robots is half of the criterion
        out = "unclear" if out == "supported" else out
        point = "not supported"
    return verdict([Comparison(out, cmp.one_seed, cmp.text, point)], 1), text, s


def claim_no_torque(metrics: pd.DataFrame) -> tuple[str, str]:
    """(5) removing the torque path lowers the dash's mean forward speed and mean air time."""
    vals, tables, quoted = {}, {}, {}
    for tag in ("none", "no_torque"):
        for k in ("mean_vx", "mean_air_time"):
            vals[(tag, k)], tables[(tag, k)] = _seeds(metrics, "dash", "flat", "proposed", k, tag)
    for k in ("mean_vx", "mean_air_time"):  # quoted over the seeds the paired interval uses
        common = sorted(set(vals[("none", k)].index) & set(vals[("no_torque", k)].index))
        for tag in ("none", "no_torque"):
            v, st = vals[(tag, k)].loc[common], tables[(tag, k)]
            quoted[(tag, k)] = _quote(v, st[st.unit.isin(common)], 3) if len(v) else "n/a"
    text = (f"mean vx {quoted[('none', 'mean_vx')]} -> {quoted[('no_torque', 'mean_vx')]} m/s, "
            f"mean air time {quoted[('none', 'mean_air_time')]} -> "
            f"{quoted[('no_torque', 'mean_air_time')]} s (with -> without torque)")
    comps = [compare_paired(vals[("none", k)].to_dict(), vals[("no_torque", k)].to_dict(),
                            f"{name} with − without", +1)
             for k, name in (("mean_vx", "vx"), ("mean_air_time", "air time"))]
    if any(c is None for c in comps):
        return "not measured", text
    lower_v, lower_a = (c.way == "supported" for c in comps)
    if all(c.one_seed for c in comps):
        text += f"; speed {'lower' if lower_v else 'not lower'}, air time {'lower' if lower_a else 'not lower'}"
    else:
        text += "; " + "; ".join(c.text for c in comps)
    return verdict(comps, 2), text
