"""Where along the command range an evaluation falls: its episodes grouped by commanded vx.

    python -m experiments.by_command runs/paper/velocity_uneven_mpc/seed1/eval/none results/probes/mpc_uneven_ideal

Reads each evaluation's episodes.csv (one row per robot: cmd_vx, fell, return, mean_vx) and
prints, per bin of the commanded forward speed, the episodes, fall rate, mean return and mean
measured vx. The bins split the velocity task's vx range (conf/task/velocity.yaml, 0.3-1.6 m/s).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

EDGES = (0.3, 0.7, 1.1, 1.6)  # [m/s]


def by_command(episodes: pd.DataFrame, edges=EDGES) -> pd.DataFrame:
    """One row per commanded-vx bin (right-closed, the first also holding its left edge):
    episodes, fall_rate, mean_return, mean_vx [m/s]."""
    bins = pd.cut(episodes.cmd_vx, list(edges), include_lowest=True)
    g = episodes.groupby(bins, observed=True)
    return pd.DataFrame({"episodes": g.size(), "fall_rate": g.fell.mean(), "mean_return": g["return"].mean(),
                         "mean_vx": g.mean_vx.mean()}).rename_axis("cmd_vx")


def main(argv: list[str] | None = None) -> dict[str, pd.DataFrame]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("evals", nargs="+", type=Path, help="evaluation directories (each with episodes.csv)")
    args = ap.parse_args(argv)
    out = {}
    for d in args.evals:
        f = d / "episodes.csv"
        if not f.is_file():
            raise SystemExit(f"{f}: no such file (give an evaluation directory, e.g. runs/<run>/seed1/eval/none)")
        out[str(d)] = t = by_command(pd.read_csv(f))
        print(f"{d}\n{t.round(3).to_string()}\n")
    return out


if __name__ == "__main__":
    main()
