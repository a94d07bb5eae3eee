"""Figures 3-6: weights over training, the dash's torque weight vs foot contacts, the no-torque
ablation; the exploration std over training of every run; and Tables III-IV at a glance.

Each plot_* returns False (and writes nothing) when it has no data."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from . import marks  # noqa: E402
from .runs import LEGS, TERRAINS, seed_table  # noqa: E402
from .stats import t_interval  # noqa: E402
from .tables import T3_CONTROLLERS, T3_RATIOS, T4_RATIOS  # noqa: E402
from .text import run_label  # noqa: E402
from .traces import air_times_from_traces, contact_vs_flight, pick_agent, speed_over_seeds, speed_over_time, trace_dt  # noqa: E402
from .weights import W_POS, W_TAU, weight_curves  # noqa: E402

DPI, FIGSIZE = 120, (7, 4)
WIDE = (10.5, 4)  # a figure whose legend sits right of its axes


def _finish(fig, ax, title: str, path: Path, fontsize: int, outside: bool = False) -> bool:
    """Title, grid and legend (none when nothing is labelled; with outside, right of the axes,
    so that many entries never cover a curve or the axis labels); write the figure and close it."""
    ax.set_title(title)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        if outside:
            ax.legend(fontsize=fontsize, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        else:
            ax.legend(fontsize=fontsize, loc="best")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return True


def _cell_colours(cells) -> dict:
    """One colour per (task, terrain, controller), in sorted order; tab20 when the ten of the
    default cycle would repeat."""
    cells = sorted(set(cells))
    cmap = plt.get_cmap("tab10" if len(cells) <= 10 else "tab20")
    return {c: cmap(i % cmap.N) for i, c in enumerate(cells)}


def _plot_curves(curves: dict, ylabel: str, title: str, path: Path) -> bool:
    if not curves:
        return False
    fig, ax = plt.subplots(figsize=WIDE)
    colours = _cell_colours(k[:3] for k in curves)
    for i, (key, c) in enumerate(curves.items()):
        n = int(c["seeds"].max())
        lw = max(1.2, 2.8 - 0.4 * i)  # later curves thinner: ones that coincide still show
        progress = "" if c["finished"].iloc[0] else f" seed {key[3]} (in progress: {int(c['env_step'].max())} steps)"
        line, = ax.plot(c["env_step"], c["mean"], lw=lw, ls="-" if not progress else "--", color=colours[key[:3]],
                        label=run_label(*key[:3]) + (f" ({n} seeds: mean, min-max band)" if n > 1 else "") + progress)
        if n > 1:
            ax.fill_between(c["env_step"], c["min"], c["max"], color=line.get_color(), alpha=0.2)
    ax.set_xlabel("training env steps per robot (policy steps of 0.02 s)")
    ax.set_ylabel(ylabel)
    ax.set_ylim(-0.02, 1.02)
    return _finish(fig, ax, title, path, fontsize=8, outside=True)


def plot_w_pos(weights: pd.DataFrame, path: Path, of: str = "") -> bool:
    """Fig. 3: w_pos (joint-position vs IK target weight) over training, every run that has it
    (``of``: the setting, added to the title)."""
    return _plot_curves(weight_curves(weights, W_POS),
                        "w_pos [-] (joint-position targets vs IK)",
                        "Fig. 3: joint-position / IK weight during training (mean over robots)" + of, path)


def plot_w_tau(weights: pd.DataFrame, path: Path, of: str = "") -> bool:
    """Fig. 4: w_tau (direct torque vs PD torque weight) over training, proposed policies."""
    curves = {k: v for k, v in weight_curves(weights, W_TAU).items() if k[2] == "proposed"}  # k[3]: a seed in progress
    return _plot_curves(curves, "w_tau [-] (direct torque vs PD torque)",
                        "Fig. 4: torque / position weight during training (mean over robots)" + of, path)


def _seed_of(tr: pd.DataFrame) -> int | None:
    """The training seed of one evaluation's traces (its seed column), None if it has none."""
    return int(tr.seed.iloc[0]) if "seed" in tr and len(tr) else None


def plot_torque_contacts(tr: pd.DataFrame, path: Path, window_s: float = 4.0, robot: int | None = None,
                         by_seed: dict[int, pd.DataFrame] | None = None) -> bool:
    """Fig. 5: one agent's w_torque over time (top) and its feet's contacts as a raster (bottom);
    with ``by_seed`` ({seed: traces}, two or more), a panel beside them of each seed's mean w_tau
    with a foot in contact and in flight (claim 4's ratio, over every robot and leg)."""
    if tr is None or tr.empty or "w_torque" not in tr:
        return False
    seeds = {k: v for k, v in (by_seed or {}).items() if not v.empty and "w_torque" in v}
    robot = pick_agent(tr) if robot is None else robot
    g = tr[tr.robot == robot].sort_values("step")
    t_end = float(g["t_s"].max())
    t0 = 1.0 if t_end >= window_s + 1.0 else float(g["t_s"].min())  # skip the first second (drop)
    g = g[(g.t_s >= t0) & (g.t_s <= t0 + window_s)]
    dt = trace_dt(tr)
    if len(seeds) > 1:
        fig = plt.figure(figsize=(10.5, 4))
        grid = fig.add_gridspec(2, 2, height_ratios=[3, 2], width_ratios=[3, 1.2])
        a1 = fig.add_subplot(grid[0, 0])
        a2 = fig.add_subplot(grid[1, 0], sharex=a1)
        _contact_flight_by_seed(fig.add_subplot(grid[:, 1]), seeds)
    else:
        fig, (a1, a2) = plt.subplots(2, 1, figsize=FIGSIZE, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    a1.plot(g["t_s"], g["w_torque"], color="C3", lw=1.4, label="w_tau (direct-torque weight)")
    a1.set_ylabel("w_tau [-]")
    a1.set_ylim(-0.02, 1.02)
    a1.grid(alpha=0.3)
    a1.legend(fontsize=8, loc="upper right")
    a1.set_title(f"Fig. 5: dash, proposed: torque weight and foot contacts (robot {robot}, seed {int(g.seed.iloc[0])})"
                 if "seed" in g else f"Fig. 5: dash, proposed: torque weight and foot contacts (robot {robot})",
                 fontsize=10)
    for i, leg in enumerate(LEGS):
        c = g[f"contact_{leg}"].to_numpy() > 0
        t = g["t_s"].to_numpy()
        spans = [(t[k] - dt, dt) for k in np.flatnonzero(c)]  # sample k covers (t - dt, t]
        a2.broken_barh(spans, (i - 0.4, 0.8), color="0.2", label="foot in contact" if i == 0 else None)
    a2.set_yticks(range(len(LEGS)), [f"{leg}" for leg in LEGS])
    a2.set_ylim(-0.6, len(LEGS) - 0.4)
    a2.invert_yaxis()
    a2.set_ylabel("leg")
    a2.set_xlabel("time in episode [s]")
    a2.legend(fontsize=8, loc="upper right", framealpha=0.9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def _contact_flight_by_seed(ax, seeds: dict[int, pd.DataFrame]) -> None:
    """Each seed's mean w_tau over its (step, leg) pairs with the foot in contact and in flight,
    one pair of markers per seed joined by a line, its contact / flight ratio above it."""
    for x, (seed, tr) in enumerate(sorted(seeds.items())):
        s = contact_vs_flight(tr, "w_torque")
        ax.plot([x, x], [s["mean_flight"], s["mean_contact"]], color="0.6", lw=1)
        ax.plot(x, s["mean_contact"], "o", color="C3", label="foot in contact" if x == 0 else None)
        ax.plot(x, s["mean_flight"], "s", mfc="none", color="C0", label="foot in flight" if x == 0 else None)
        if s["mean_flight"] > 0:
            ax.annotate(f"{s['mean_contact'] / s['mean_flight']:.2f}", (x, max(s["mean_contact"], s["mean_flight"])),
                        textcoords="offset points", xytext=(0, 5), ha="center", fontsize=7)
    ax.set_xticks(range(len(seeds)), [str(k) for k in sorted(seeds)])
    ax.set_xlim(-0.6, len(seeds) - 0.4)
    ax.set_xlabel("training seed")
    ax.set_ylabel("mean w_tau [-]")
    ax.set_title("every robot: contact vs flight\n(number: the ratio, claim 4)", fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="lower right")


def plot_no_torque(tr_none, tr_abl, path: Path) -> bool:
    """Fig. 6: dash proposed with vs without the torque path: vx over time and air-time histogram.

    tr_none, tr_abl: one evaluation's traces, or {seed: traces}. With several seeds (those that
    have both), the speed is the mean over seeds of each seed's robot mean, with the seeds'
    min-max band, and the histogram pools the seeds' flight phases; with one, mean ± std over robots."""
    none = tr_none if isinstance(tr_none, dict) else ({} if tr_none is None else {_seed_of(tr_none): tr_none})
    abl = tr_abl if isinstance(tr_abl, dict) else ({} if tr_abl is None else {_seed_of(tr_abl): tr_abl})
    seeds = sorted(s for s in none if s in abl and not none[s].empty and not abl[s].empty)
    if not seeds:
        return False
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4), gridspec_kw={"width_ratios": [3, 2]})
    air = {}
    for by_seed, lab, col, ls in ((none, "with torque (plain)", "C0", "-"), (abl, "torque removed", "C1", "--")):
        if len(seeds) > 1:
            s = speed_over_seeds({k: by_seed[k] for k in seeds})
            a1.plot(s["t_s"], s["mean"], color=col, lw=1.3, ls=ls, label=f"{lab}: mean over seeds")
            a1.fill_between(s["t_s"], s["min"], s["max"], color=col, alpha=0.2, label=f"{lab}: seeds' min-max")
        else:
            s = speed_over_time(by_seed[seeds[0]])
            a1.plot(s["t_s"], s["mean"], color=col, lw=1.3, ls=ls, label=f"{lab}: mean over robots")
            a1.fill_between(s["t_s"], s["mean"] - s["std"].fillna(0), s["mean"] + s["std"].fillna(0),
                            color=col, alpha=0.2, label=f"{lab}: ± std")
        air[lab] = (np.concatenate([air_times_from_traces(by_seed[k])["air_s"].to_numpy() for k in seeds]), col)
    a1.set_xlabel("time in episode [s]")
    a1.set_ylabel("forward body speed vx [m/s]")
    a1.set_title("forward speed (robots still in their episode)", fontsize=10)
    a1.grid(alpha=0.3)
    a1.legend(fontsize=7, loc="best")
    allv = np.concatenate([v for v, _ in air.values()]) if air else np.array([])
    if allv.size:
        top = max(float(np.percentile(allv, 99.5)), 0.04)  # a rare long flight would squash the rest
        bins = np.linspace(0.0, top + 1e-9, 25)
        for lab, (v, col) in air.items():
            if v.size:
                a2.hist(v, bins=bins, density=True, histtype="step", lw=1.5, color=col,
                        ls="-" if lab.startswith("with") else "--",
                        label=f"{lab}: mean {v.mean():.3f} s (n={v.size})")
    else:
        a2.text(0.5, 0.5, "no complete flight phases", ha="center", va="center", transform=a2.transAxes)
    a2.set_xlabel("air time per flight phase [s] (to its 99.5th pct.)")
    a2.set_ylabel("density [1/s]")
    a2.set_title("foot air-time distribution (all legs)", fontsize=10)
    a2.grid(alpha=0.3)
    if a2.get_legend_handles_labels()[0]:
        a2.legend(fontsize=7, loc="best")
    named = [k for k in seeds if k is not None]
    of = (f", training seed {named[0]}" if len(named) == 1 else
          f", training seeds {', '.join(map(str, named))}" if named else "")
    fig.suptitle(f"Fig. 6: dash, proposed policy with vs without the torque command{of}")
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def plot_action_std(training: pd.DataFrame, legacy: pd.DataFrame, path: Path) -> bool:
    """Mean action std per iteration of each run (training.csv), and as one marker at its last
    iteration the final std of each earlier run (legacy summary.json: final_action_std)."""
    have_legacy = len(legacy) and "final_action_std" in legacy
    if not len(training) and not have_legacy:
        return False
    fig, ax = plt.subplots(figsize=WIDE)
    cells = ([tuple(k) for k in training[["task", "terrain", "controller"]].drop_duplicates().to_numpy()]
             if len(training) else [])
    if have_legacy:
        cells += [(r.task, r.terrain, r.controller) for r in legacy.dropna(subset=["final_action_std"]).itertuples()]
    colours = _cell_colours(cells)
    if len(training):  # one colour per cell, its seeds drawn alike and named once
        styles = ("-", "--", ":", "-.")
        for cell_key, g in training.groupby(["task", "terrain", "controller"]):
            runs = list(g.groupby(["seed", "setup"]))
            for i, ((seed, setup), r) in enumerate(runs):
                ax.plot(r.iteration, r.action_std, lw=1.1, color=colours[cell_key], ls=styles[i % len(styles)],
                        label=f"{run_label(*cell_key)} ({len(runs)} seed{'s' if len(runs) > 1 else ''})"
                        if i == 0 else None)
    if have_legacy:
        for k, r in enumerate(legacy.dropna(subset=["final_action_std"]).itertuples()):
            ax.plot([r.iterations - 1], [r.final_action_std], marker="o", ls="none", mec="k", ms=6,
                    color=colours[(r.task, r.terrain, r.controller)],
                    label="earlier runs' final std (legged_gym recipe, ideal motors; colour: its cell)"
                    if k == 0 else None)
    ax.set_xlabel("PPO iteration")
    ax.set_ylabel("mean action std [-] (actions clipped to [-1, 1])")
    ax.set_ylim(bottom=0.0)
    setups = ", ".join(sorted({str(x) for x in training["setup"]})) if len(training) else ""
    title = "exploration noise over training" + (f" (recipe, motors: {setups}; line style: seed)" if setups else "")
    return _finish(fig, ax, title, path, fontsize=7, outside=True)


# (panel title, task, terrains, controllers, ratio columns of its table)
_TABLE_PANELS = (
    ("Table III: velocity tracking", "velocity", TERRAINS, T3_CONTROLLERS, T3_RATIOS),
    ("Table IV: dash (flat)", "dash", ("flat",), ("proposed", "hybrid"), T4_RATIOS),
)


def plot_tables(metrics: pd.DataFrame, t3: pd.DataFrame, t4: pd.DataFrame, path: Path) -> bool:
    """Tables III-IV at a glance: each cell's return per seed (dots) with the mean and its 95%
    t interval (bar), and the unit-free ratios, ours against the paper's (the only figures of
    the paper's tables comparable with ours: its returns have no stated units)."""
    if metrics.empty or "mean_return" not in metrics:
        return False
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), gridspec_kw={"width_ratios": [5, 2, 3]})
    for ax, (title, task, terrains, ctrls, _) in zip(axes[:2], _TABLE_PANELS):
        ticks, lowest = [], 0.0  # the axis starts at 0 unless a return or an interval goes below
        for i, (terrain, c) in enumerate((t, c) for t in terrains for c in ctrls):
            st = seed_table(metrics, task, terrain, c)
            vals = st["mean_return"].dropna().to_numpy(float) if "mean_return" in st else np.array([])
            ticks.append(f"{terrain}\n{c}{marks.mark(st) if len(vals) else ''}")
            if not len(vals):
                ax.text(i, 0, "not run", ha="center", va="bottom", fontsize=7, rotation=90, color="0.4")
                continue
            iv = t_interval(vals)
            lowest = min(lowest, float(vals.min()), iv.lo if iv.has_interval else 0.0)
            col = f"C{ctrls.index(c)}"
            ax.plot(np.full(len(vals), i) + np.linspace(-0.12, 0.12, len(vals)), vals, "o", ms=4, color=col,
                    alpha=0.8, label=None)
            ax.errorbar([i + 0.25], [iv.mean], yerr=[[iv.half], [iv.half]] if iv.has_interval else None,
                        fmt="_", ms=14, color="k", capsize=3, lw=1.2)
        ax.set_xticks(range(len(ticks)), ticks, fontsize=8)
        ax.set_xlim(-0.6, len(ticks) - 0.4)
        ax.set_ylabel("episode return (ours)")
        ax.set_ylim(bottom=lowest)
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
    ax = axes[2]
    labels, lowest = [], 0.0
    for t, (_, _, terrains, _, ratios) in zip((t3, t4), _TABLE_PANELS):
        for terrain in terrains:
            for col in ratios:
                if terrain not in t.index or col not in t:
                    continue
                i = len(labels)
                labels.append(terrain + "\n" + col.replace("_over_", "/\n"))
                ours = t.loc[terrain, col]
                ax.plot([i], [t.loc[terrain, col + "_paper"]], "s", mfc="none", mec="C3", ms=8,
                        label="paper" if i == 0 else None)
                if isinstance(ours, str):
                    ax.text(i, 0.05, "not run", ha="center", fontsize=7, rotation=90, color="0.4")
                else:
                    lowest = min(lowest, float(ours))
                    ax.plot([i], [ours], "o", color="k", ms=6, label="ours (ratio of seed means)" if i == 0 else None)
    ax.axhline(1.0, color="0.5", lw=0.8)
    ax.set_xticks(range(len(labels)), labels, fontsize=7)
    ax.set_xlim(-0.6, len(labels) - 0.4)
    ax.set_ylabel("ratio of returns [-]")
    ax.set_ylim(bottom=lowest)
    ax.set_title("ratios: ours vs the paper's", fontsize=10)
    ax.grid(alpha=0.3, axis="y")
    ax.legend(fontsize=7, loc="best")
    fig.suptitle("Returns per seed (dots), mean and 95% t interval over seeds (black; none for one seed)"
                 f"; {marks.MARK}: breaks a physics sanity bound", fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return True


def plot_weights_per_leg(weights: dict[str, pd.DataFrame], traces: dict[str, pd.DataFrame], path: Path,
                         member: str = "torque") -> bool:
    """Issue 41's granularity figure: left, each leg's ``member`` weight over training (mean over
    the seeds of each arm: ``weights`` label -> weights.csv rows with <member>@<leg> columns);
    right, at evaluation, each leg's weight while that foot is in contact and in flight
    (``traces`` label -> traces.csv rows with w_<member>@<leg> and contact_<leg>)."""
    weights = {k: v for k, v in weights.items() if v is not None and f"{member}@{LEGS[0]}" in v}
    traces = {k: v for k, v in traces.items() if v is not None and f"w_{member}@{LEGS[0]}" in v}
    if not weights and not traces:
        return False
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4))
    styles = ["-", "--", ":", "-."]
    for j, (label, w) in enumerate(weights.items()):
        mean = w.groupby("env_step").mean(numeric_only=True)
        for i, leg in enumerate(LEGS):
            a1.plot(mean.index, mean[f"{member}@{leg}"], color=f"C{i}", ls=styles[j % 4], lw=1.2,
                    label=f"{leg}, {label}")
    a1.set_xlabel("training env steps per robot (policy steps of 0.02 s)")
    a1.set_ylabel(f"w_{member} of the leg [-]")
    a1.set_ylim(-0.02, 1.02)
    a1.set_title("per-leg weight during training (mean over robots and seeds)", fontsize=9)
    a1.grid(alpha=0.3)
    a1.legend(fontsize=6, ncol=2)
    width = 0.8 / max(1, 2 * len(traces))
    for j, (label, tr) in enumerate(traces.items()):
        for k, (state, on) in enumerate((("contact", 1), ("flight", 0))):
            vals = [tr.loc[tr[f"contact_{leg}"] == on, f"w_{member}@{leg}"].mean() for leg in LEGS]
            x = np.arange(len(LEGS)) + (2 * j + k - len(traces) + 0.5) * width
            a2.bar(x, vals, width, color=f"C{2 * j + k}", label=f"{label}: foot in {state}")
    a2.set_xticks(range(len(LEGS)), LEGS)
    a2.set_ylabel(f"mean w_{member} of the leg at evaluation [-]")
    a2.set_title("is a leg's torque weight higher while its foot is down?", fontsize=9)
    a2.grid(alpha=0.3, axis="y")
    a2.set_ylim(0.0, 1.2)  # room above the bars for the legend
    if traces:
        a2.legend(fontsize=7, loc="upper center", ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=DPI, bbox_inches="tight")
    plt.close(fig)
    return True
