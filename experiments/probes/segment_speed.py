"""Probe: is a training faster alone on both cores or side by side with another? Seconds per
iteration over iteration ranges of one run, from its TensorBoard wall times.

Answer recorded in results/speed/*_alone_vs_side_by_side.json, dash_hybrid_interleaved.json and
docs/speed.md ("Alone or side by side": side by side on uneven ground and the dash).

    python -m experiments.probes.segment_speed runs/paper/velocity_flat_hybrid/seed1 1000-1064 1070-1237 \
        --label "side by side" --label "alone, 2 workers" [--out results/speed/x.json]

For comparing two ways of running the same training (side by side with another, or alone on
both cores) over neighbouring iterations of one run: the iterations' cost depends on how far
training is (episode lengths, resets), so ranges of one run a few dozen iterations apart
compare the way of running, not the policy. A step between two logs longer than ``--gap``
seconds (the run was stopped and resumed) is left out.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from a1_softmix import cli
from experiments.probes.side_by_side_speed import iteration_times


def segment_s_per_it(t: np.ndarray, lo: int, hi: int, gap: float = 120.0) -> tuple[float, int]:
    """(s per iteration, iterations counted) over logged iterations lo..hi of t ((k, 2) [wall s,
    iteration], sorted by wall time), counting only steps from one logged iteration to the next
    that take at most ``gap`` seconds. An iteration logged twice (a run killed and resumed from
    an earlier checkpoint redoes iterations) counts once: its last log, and the steps of the
    abandoned logs are left out."""
    seg = t[(t[:, 1] >= lo) & (t[:, 1] <= hi)]
    _, last = np.unique(seg[::-1, 1], return_index=True)  # the last log of each iteration
    seg = seg[np.sort(len(seg) - 1 - last)]
    dt, dit = np.diff(seg[:, 0]), np.diff(seg[:, 1])
    keep = (dt <= gap) & (dit > 0)
    n = int(dit[keep].sum())
    if n == 0:
        raise ValueError(f"no timed iteration in {lo}-{hi}")
    return float(dt[keep].sum() / n), n


def parse_range(text: str) -> tuple[int, int]:
    lo, sep, hi = text.partition("-")
    if not sep or not lo.isdigit() or not hi.isdigit() or int(hi) <= int(lo):
        raise SystemExit(f"range {text!r}: give LO-HI iterations, LO < HI (e.g. 1000-1064)")
    return int(lo), int(hi)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("ranges", nargs="+", help="iteration ranges LO-HI")
    ap.add_argument("--label", action="append", default=[], help="one per range, in order")
    ap.add_argument("--gap", type=float, default=120.0, help="longest step [s] still counted")
    ap.add_argument("--out", type=Path, default=None, help="also write the result as JSON here")
    a = ap.parse_args()
    if a.label and len(a.label) != len(a.ranges):
        raise SystemExit(f"--label: {len(a.label)} given for {len(a.ranges)} ranges; give one per range or none")
    t = iteration_times(a.run)
    res = {"run": str(a.run), "segments": []}
    for i, text in enumerate(a.ranges):
        lo, hi = parse_range(text)
        s, n = segment_s_per_it(t, lo, hi, a.gap)
        res["segments"].append({"label": a.label[i] if a.label else text, "iterations": [lo, hi],
                                "iterations_timed": n, "s_per_it": round(s, 3)})
    cli.write_result(res, "experiments.probes.segment_speed", a.out)


if __name__ == "__main__":
    main()
