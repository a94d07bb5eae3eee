"""Probe: at which commanded speeds does an evaluation fall? Its episodes grouped by commanded vx.

Answer recorded in results/probes/README.md, "Why the MPC falls on uneven ground" (the MPC
falls above 1.1 m/s under the A1's motor curve, not under the ideal motors).

    python -m experiments.probes.by_command runs/paper/velocity_uneven_mpc/seed1/eval/none results/probes/mpc_uneven_ideal

Reads each evaluation's episodes.csv (one row per robot: cmd_vx, fell, return, mean_vx) and
prints, per bin of the commanded forward speed, the episodes, fall rate, mean return and mean
measured vx. The bins split the velocity task's vx range (conf/task/velocity.yaml, 0.3-1.6 m/s).
``--plot out.png`` draws each evaluation's fall rate per bin as grouped bars, labelled by
``--labels`` (default: the directory names).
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


def plot_falls(tables: dict[str, pd.DataFrame], out: Path, title: str = "") -> None:
    """Grouped bars: fall rate [%] per commanded-vx bin, one bar colour per evaluation."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(tables)
    # pd.cut's include_lowest widens the first bin's left edge a little (0.299): label by edges
    bins = [f"{'[' if j == 0 else '('}{iv.left:.1f}, {iv.right:.1f}]"
            for j, iv in enumerate(next(iter(tables.values())).index)]
    width = 0.8 / len(names)
    fig, ax = plt.subplots(figsize=(6.4, 3.6))
    for i, name in enumerate(names):
        t = tables[name]
        xs = [j + (i - (len(names) - 1) / 2) * width for j in range(len(t))]
        bars = ax.bar(xs, 100 * t.fall_rate, width, label=name)
        ax.bar_label(bars, [f"{int(n)}" for n in t.episodes], fontsize=7, padding=1)
    ax.set_xticks(range(len(bins)), [b + " m/s" for b in bins])
    ax.set_xlabel("commanded forward speed (bar labels: episodes)")
    ax.set_ylabel("episodes ending in a fall [%]")
    ax.set_title(title, fontsize=9)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out, dpi=120)
    plt.close(fig)


def main(argv: list[str] | None = None) -> dict[str, pd.DataFrame]:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("evals", nargs="+", type=Path, help="evaluation directories (each with episodes.csv)")
    ap.add_argument("--plot", type=Path, help="write the fall rates per bin as a PNG here")
    ap.add_argument("--labels", nargs="+", help="one legend label per evaluation (default: its directory name)")
    ap.add_argument("--title", default="")
    args = ap.parse_args(argv)
    if args.labels and len(args.labels) != len(args.evals):
        raise SystemExit(f"--labels: give {len(args.evals)} labels, one per evaluation (got {len(args.labels)})")
    out = {}
    for d in args.evals:
        f = d / "episodes.csv"
        if not f.is_file():
            raise SystemExit(f"{f}: no such file (give an evaluation directory, e.g. runs/<run>/seed1/eval/none)")
        out[str(d)] = t = by_command(pd.read_csv(f))
        print(f"{d}\n{t.round(3).to_string()}\n")
    if args.plot:
        labels = args.labels or [d.name for d in args.evals]
        plot_falls(dict(zip(labels, out.values())), args.plot, args.title)
        print(f"wrote {args.plot}")
    return out


if __name__ == "__main__":
    main()
