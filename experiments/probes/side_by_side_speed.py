"""Probe: how much slower is uneven ground than flat per iteration? Seconds per iteration of two
trainings over the wall-clock time they ran side by side.

Answer recorded in results/speed/uneven_vs_*.json and docs/speed.md (1.04-1.34 times).

    python -m experiments.probes.side_by_side_speed runs/paper/velocity_uneven_proposed/seed1 \
        runs/paper/velocity_flat_proposed/seed1 [--min-iterations 200]

Two runs that shared the machine (joblib, one worker each) saw the same load, so their
iteration times over those hours compare terrain with terrain, not machine state with machine
state. The times come from each run's own TensorBoard events (the wall time rsl-rl logs
with every iteration), split into the windows where both were logging: a gap of more than
``--gap`` seconds in either run ends a window (a run stopped, or the session ended).
"""

from __future__ import annotations

import argparse
import glob
from pathlib import Path

import numpy as np

from a1_softmix import cli


def iteration_times(run: Path) -> np.ndarray:
    """(k, 2) [wall time s, iteration] of every logged iteration, over all event files."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    pts = []
    for f in sorted(glob.glob(str(run / "events.out.tfevents.*"))):
        ea = EventAccumulator(f, size_guidance={"scalars": 0})
        ea.Reload()
        pts += [(e.wall_time, e.step) for e in ea.Scalars("Perf/collection_time")]
    if not pts:
        raise SystemExit(f"{run}: no TensorBoard events with Perf/collection_time")
    return np.array(sorted(pts))


def windows(t: np.ndarray, gap: float) -> list[tuple[float, float]]:
    """Contiguous stretches of logging times t (sorted, s): broken where a step exceeds gap."""
    cut = np.flatnonzero(np.diff(t) > gap)
    starts = np.r_[t[0], t[cut + 1]]
    ends = np.r_[t[cut], t[-1]]
    return list(zip(starts, ends))


def overlap(a: list, b: list) -> list[tuple[float, float]]:
    out = []
    for a0, a1 in a:
        for b0, b1 in b:
            lo, hi = max(a0, b0), min(a1, b1)
            if hi > lo:
                out.append((lo, hi))
    return out


def side_by_side(run_a: Path, run_b: Path, gap: float = 120.0) -> dict:
    ta, tb = iteration_times(run_a), iteration_times(run_b)
    shared = overlap(windows(ta[:, 0], gap), windows(tb[:, 0], gap))
    res = {"windows": [], "a": str(run_a), "b": str(run_b)}
    tot = {"a": [0, 0.0], "b": [0, 0.0]}
    for lo, hi in shared:
        row = {"start_unix": round(lo), "hours": round((hi - lo) / 3600, 3)}
        for key, t in (("a", ta), ("b", tb)):
            inside = t[(t[:, 0] >= lo) & (t[:, 0] <= hi)]
            n = len(inside) - 1  # iterations completed between the first and last log inside
            span = inside[-1, 0] - inside[0, 0] if n > 0 else 0.0
            row[f"{key}_iterations"] = [int(inside[0, 1]), int(inside[-1, 1])] if len(inside) else None
            row[f"{key}_s_per_it"] = round(span / n, 3) if n > 0 else None
            if n > 0:
                tot[key][0] += n
                tot[key][1] += span
        res["windows"].append(row)
    for key in ("a", "b"):
        n, span = tot[key]
        res[f"{key}_iterations_side_by_side"] = n
        res[f"{key}_s_per_it"] = round(span / n, 3) if n else None
    if res["a_s_per_it"] and res["b_s_per_it"]:
        res["a_over_b"] = round(res["a_s_per_it"] / res["b_s_per_it"], 3)
    return res


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_a", type=Path)
    ap.add_argument("run_b", type=Path)
    ap.add_argument("--gap", type=float, default=120.0, help="seconds without a log that end a window")
    ap.add_argument("--min-iterations", type=int, default=200)
    ap.add_argument("--out", type=Path, default=None, help="also write the result as JSON here")
    a = ap.parse_args()
    res = side_by_side(a.run_a, a.run_b, a.gap)
    cli.write_result(res, "experiments.probes.side_by_side_speed", a.out)
    if min(res["a_iterations_side_by_side"], res["b_iterations_side_by_side"]) < a.min_iterations:
        raise SystemExit(f"fewer than {a.min_iterations} iterations side by side: not a measurement")


if __name__ == "__main__":
    main()
