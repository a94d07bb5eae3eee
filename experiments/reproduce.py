"""The whole paper pipeline: ``python -m experiments.reproduce scale=paper|smoke``.

Stages run one after another, each as its own process: the uneven and dash training sweeps
two trainings at a time, one worker each (Hydra's joblib launcher, ``SIDE_BY_SIDE``), every
other stage one job at a time on every core (the faster way for each: below). Every stage can
be interrupted and started again: trainings resume from their last checkpoint and skip when finished; evaluations
skip when their metrics.json was made from the same config and policy file (its
``fingerprint``; code changes do not count, each metrics.json names its commit, and
``eval.redo=true`` runs them again). Paper scale trains into runs/paper and writes results/.

Smoke scale is a pipeline check, not evidence: every stage at a tiny size, its console and its
report say so, and no claim gets a verdict. Its stages run in scratch/smoke/ (``SMOKE_DIR``), so
that its trainings and evaluations (scratch/smoke/runs/smoke/) sit beside its report
(scratch/smoke/results) and never mix with runs/ or results/.
"""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import pandas as pd

from a1_softmix.config import controller_trainable
from a1_softmix.legacy_tensorboard import training_csv_from_tensorboard
from experiments import plan as plan_mod
from experiments.plan import BASELINES, MPC_EVAL_SEEDS, SETTINGS, Setting
from experiments.report.runs import parse_run_name, run_cell
from experiments.report.traces import COLUMNS as TRACE_COLUMNS

ROOT = Path(__file__).resolve().parent.parent
# The runs trained before the actuator models, pyramid friction and the paper's PPO recipe
# (legged_gym settings, ideal motors, implicit friction cone): kept for the history in
# results/STATUS.md and the action-std figure, never mixed into the tables.
LEGACY = ROOT / "results" / "runs_legacy"
# Where a smoke pipeline runs: the Hydra run directories (runs/<scale>/...) are relative to it.
SMOKE_DIR = ROOT / "scratch" / "smoke"
SMOKE_BANNER = ("[reproduce] scale=smoke: a PIPELINE CHECK, not evidence. Every stage runs at a tiny size into "
                "scratch/smoke/ (runs/ and results/ are not touched); its numbers say nothing about the paper.")


@dataclass
class Stage:
    name: str
    argv: list[str]
    cost: float  # relative expected wall time at the stage's scale, for the ETA


# Alone, a training's workers idle while its main process learns and hands out steps; a second
# training beside it fills those gaps. So the uneven and dash trainings, whose steps cost the
# most, run two at a time on one core each (Hydra's joblib launcher), and the flat velocity ones
# alone on both cores. The measurements behind this: docs/speed.md, "Alone or side by side".
SIDE_BY_SIDE = ["hydra/launcher=joblib", "hydra.launcher.n_jobs=2", "env.num_workers=1", "train.torch_threads=1"]


def work_dir(scale: str) -> Path:
    """Where the stages run: the repository at paper scale, SMOKE_DIR for the smoke check."""
    return ROOT if scale == "paper" else SMOKE_DIR


def setting_stages(st: Setting, scale: str) -> list[Stage]:
    """The trainings and evaluations of one setting other than the tables' (plan.SETTINGS):
    its cells trained on its engine, two at a time, one worker each (measured on MuJoCo under
    a1_dc_motor: a pair takes 59-62 min each, one flat cell alone on both cores 30.6 min, so the
    two ways train at one pace; a pair keeps both cores busy through each PPO update, which
    runs on one: README.md's table of settings); then every policy evaluated on the protocol in
    each of its engines, the no-torque ablation of every proposed policy, and the MPC under its
    physics."""
    s = f"scale={scale}"
    paper = scale == "paper"
    cells, baselines = plan_mod.setting_cells(st)
    phys = list(st.overrides)
    ground = [o for o in phys if not o.startswith("env.sim.engine=")]  # the physics but the engine

    def seeds(of: tuple) -> str:
        return "seed=" + ",".join(map(str, of))

    groups: dict[tuple, list] = {}  # (task, terrain, seeds) -> controllers, in plan order
    for t, tr, c in cells:
        groups.setdefault((t, tr, st.seeds[scale]), []).append(c)
    for t, tr, c in baselines:
        if st.baseline_seeds.get(scale):
            groups.setdefault((t, tr, st.baseline_seeds[scale]), []).append(c)
    out = []
    for (t, tr, sd), ctrls in groups.items():
        n = len(ctrls) * len(sd)
        argv = ["-m", "a1_softmix.train", "-m", *SIDE_BY_SIDE, f"+task={t}", f"terrain={tr}",
                "controller=" + ",".join(ctrls), seeds(sd), *phys, s]
        out.append(Stage(f"train {t}/{tr}/{','.join(ctrls)} under {st.name} (seeds {','.join(map(str, sd))})", argv,
                         0.35 * n if paper else 14 + 4 * n))
    for engine in st.engines:
        where = f"under {st.name} in {engine}"
        ev = ["-m", "a1_softmix.evaluate", "-m", *ground, f"env.sim.engine={engine}", s]
        per = 0.02 if engine == "mujoco" else 0.05
        for (t, tr, sd), ctrls in groups.items():
            n = len(ctrls) * len(sd)
            out.append(Stage(f"evaluate {t}/{tr}/{','.join(ctrls)} {where}",
                             [*ev, f"+task={t}", f"terrain={tr}", "controller=" + ",".join(ctrls), seeds(sd),
                              f"eval.trained_engine={st.engine}"], per * n if paper else 6 + 3 * n))
            if "proposed" in ctrls:
                out.append(Stage(f"evaluate the no-torque ablation of {t}/{tr}/proposed {where}",
                                 [*ev, f"+task={t}", f"terrain={tr}", "controller=proposed", "ablation=no_torque",
                                  seeds(sd), f"eval.trained_engine={st.engine}"],
                                 per * len(sd) if paper else 6 + 3 * len(sd)))
        if st.mpc:
            k = len(MPC_EVAL_SEEDS[scale])
            out.append(Stage(f"evaluate the MPC (velocity x flat,uneven x {k} eval seeds) {where}",
                             [*ev, "+experiment=mpc", "eval.seed=" + ",".join(map(str, MPC_EVAL_SEEDS[scale]))],
                             (0.9 if engine == "pybullet" else 0.3) if paper else 8 + 6 * k))
    return out


def open_question_stages(scale: str) -> list[Stage]:
    """The open questions' trainings (plan.VARIANTS, under plan.OPEN_SETTING, two at a time)
    and their evaluations in each of the setting's engines."""
    st, s = SETTINGS[plan_mod.OPEN_SETTING], f"scale={scale}"
    paper = scale == "paper"
    ground = [o for o in st.overrides if not o.startswith("env.sim.engine=")]
    out = []
    for v in plan_mod.VARIANTS:
        groups: dict[tuple, list] = {}
        for t, tr, c in v.cells:
            groups.setdefault((t, tr), []).append(c)
        seeds = "seed=" + ",".join(map(str, v.seeds[scale]))
        for (t, tr), ctrls in groups.items():
            cell = [f"+task={t}", f"terrain={tr}", "controller=" + ",".join(ctrls), seeds, *v.overrides]
            n = len(ctrls) * len(v.seeds[scale])
            out.append(Stage(f"train {t}/{tr}/{','.join(ctrls)}, {v.label} ({v.question})",
                             ["-m", "a1_softmix.train", "-m", *SIDE_BY_SIDE, *cell, *st.overrides, s],
                             0.35 * n if paper else 20 + 2 * n))
            for engine in st.engines:
                out.append(Stage(f"evaluate {t}/{tr}/{','.join(ctrls)}, {v.label}, in {engine}",
                                 ["-m", "a1_softmix.evaluate", "-m", *cell, *ground, f"env.sim.engine={engine}",
                                  f"eval.trained_engine={st.engine}", s],
                                 (0.02 if engine == "mujoco" else 0.05) * n if paper else 10 + n))
    return out


OPEN_QUESTIONS = "open_questions"  # settings=...,open_questions: the issue-41 stages (under plan.OPEN_SETTING)
CHOICES = (*SETTINGS, OPEN_QUESTIONS)


def stages(scale: str, out: Path, settings: tuple[str, ...] = CHOICES) -> list[Stage]:
    """The pipeline's stages: the tables' setting, then each other setting of plan.SETTINGS
    (``setting_stages``), then the report, for the settings named. Costs: at paper scale the
    trainings' hours dominate (relative s/it per cell, docs/speed.md); at smoke scale every job
    is mostly its process start, so a stage costs its seconds in a measured smoke run, by its
    number of jobs (docs/speed.md)."""
    s = f"scale={scale}"
    st = SETTINGS["tables"]  # its seeds and the baselines' (its cells are the sweep files' table3, table4)
    seeds = "seed=" + ",".join(map(str, st.seeds[scale]))
    base_seeds = st.baseline_seeds[scale]
    base = [*(["-m"] if len(base_seeds) > 1 else []), "seed=" + ",".join(map(str, base_seeds))]
    train, evaluate = ["-m", "a1_softmix.train", "-m", *SIDE_BY_SIDE], ["-m", "a1_softmix.evaluate", "-m"]
    n = len(st.seeds[scale])
    runs = work_dir(scale) / "runs" / scale
    paper = scale == "paper"

    def cost(at_paper: float, at_smoke: float) -> float:
        return at_paper if paper else at_smoke

    evaluations = [
        Stage("evaluate Table III policies", [*evaluate, "+experiment=table3", seeds, s], cost(0.1 * n, 13 + 24 * n)),
        Stage("evaluate Table IV policies", [*evaluate, "+experiment=table4", seeds, s], cost(0.05 * n, 8 + 4 * n)),
        *[Stage(f"evaluate the {c} baseline ({t}, {tr})",
                ["-m", "a1_softmix.evaluate", f"+task={t}", f"terrain={tr}", f"controller={c}", *base, s],
                cost(0.03 * len(base_seeds), 16))
          for t, tr, c in BASELINES],
        Stage(f"evaluate the MPC (velocity x flat,uneven x {len(MPC_EVAL_SEEDS[scale])} eval seeds)",
              [*evaluate, "+experiment=mpc", "eval.seed=" + ",".join(map(str, MPC_EVAL_SEEDS[scale])), s],
              cost(0.9, 10 + 32 * len(MPC_EVAL_SEEDS[scale]))),
        Stage("evaluate the no-torque ablation (velocity x flat,uneven)",
              [*evaluate, "+experiment=ablation", seeds, s], cost(0.1 * n, 8 + 14 * n)),
        Stage("evaluate the no-torque ablation (dash)",
              [*evaluate, "+task=dash", "controller=proposed", "ablation=no_torque", seeds, s], cost(0.05 * n, 8 + 4 * n)),
    ]
    tables = [
        *[Stage(f"train the {c} baseline ({t}, {tr}, seed {','.join(map(str, base_seeds))})",
                ["-m", "a1_softmix.train", f"+task={t}", f"terrain={tr}", f"controller={c}", *base, s],
                cost(1.0 * len(base_seeds), 40))
          for t, tr, c in BASELINES],
        # a command-line terrain= replaces the sweep file's terrain axis (Hydra's basic sweeper)
        Stage(f"train Table III flat policies (velocity x flat x proposed,hybrid x {n} seeds, one at a time)",
              ["-m", "a1_softmix.train", "-m", "+experiment=table3", "terrain=flat", seeds, s], cost(2.0 * n, 14 + 50 * n)),
        Stage(f"train Table III uneven policies (velocity x uneven x proposed,hybrid x {n} seeds, two at a time)",
              [*train, "+experiment=table3", "terrain=uneven", seeds, s], cost(2.6 * n, 15 + 20 * n)),
        Stage(f"train Table IV policies (dash x flat x proposed,hybrid x {n} seeds, two at a time)",
              [*train, "+experiment=table4", seeds, s], cost(2.2 * n, 16 + 20 * n)),
        *evaluations,
        # the sim-to-sim check: every evaluation again in MuJoCo, on the same protocol, into
        # eval/<tag>_mujoco beside the PyBullet one (docs/engines.md), of the PyBullet-trained run
        *[Stage(f"{e.name} in MuJoCo (sim-to-sim)", [*e.argv, "env.sim.engine=mujoco", "eval.trained_engine=pybullet"],
                0.5 * e.cost) for e in evaluations],
    ] if "tables" in settings else []
    others = [x for name in settings if name in SETTINGS and name != "tables" for x in setting_stages(SETTINGS[name], scale)]
    if OPEN_QUESTIONS in settings:
        others += open_question_stages(scale)
    return [
        *tables,
        *others,
        Stage("figures, tables, report",
              ["-m", "experiments.report", "--runs", str(runs), "--out", str(out), "--scale", scale,
               *(["--legacy", str(LEGACY)] if scale == "paper" and LEGACY.is_dir() else [])], cost(0.01, 18)),
        Stage("collect policies and summaries", ["collect", str(runs), str(out)], cost(0.01, 1)),
        Stage("GIFs of every seed-1 policy", ["gifs", str(runs), str(out / "gifs"), "4.0" if scale == "paper" else "0.4"],
              cost(0.02, 118)),
    ]


def collect(runs: Path, out: Path) -> None:
    """Copy what a reader needs (no logs, no checkpoints) from runs/ into out/runs/."""
    keep = ("summary.json", "weights.csv", "training.csv", "policy.pt", "policy.onnx")
    for run in sorted(runs.glob("*/seed*")):
        cell = run_cell(run.parent.name)
        if not (run / "summary.json").exists() and (cell is None or controller_trainable(cell[2])):
            continue  # still training (or just started): only finished runs belong in results/
        dst = out / "runs" / run.parent.name / run.name
        if not (run / "training.csv").exists():
            training_csv_from_tensorboard(run)  # runs started before the trainer wrote it
        for name in keep:
            if (run / name).exists():
                dst.mkdir(parents=True, exist_ok=True)
                shutil.copy2(run / name, dst / name)
        if (run / ".hydra" / "config.yaml").exists():
            dst.mkdir(parents=True, exist_ok=True)
            shutil.copy2(run / ".hydra" / "config.yaml", dst / "config.yaml")
        for ev in sorted((run / "eval").glob("*")):
            for name in ("metrics.json", "episodes.csv"):
                if (ev / name).exists():
                    (dst / "eval" / ev.name).mkdir(parents=True, exist_ok=True)
                    shutil.copy2(ev / name, dst / "eval" / ev.name / name)
            if run.parent.name.startswith("dash_") and (ev / "traces.csv").exists():
                # claim 4 and figs. 5-6 read traces: every robot, so the report on results/
                # gives the numbers it gives on runs/, but only the columns it reads (0.4-0.5 MB gzip'd;
                # the per-leg weights w_<member>@<leg> of a leg- or joint-granular policy too)
                tr = pd.read_csv(ev / "traces.csv")
                cols = [c for c in TRACE_COLUMNS if c in tr] + [c for c in tr if c.startswith("w_") and "@" in c]
                (dst / "eval" / ev.name / "traces.csv").unlink(missing_ok=True)  # the old trimmed copy
                tr[cols].to_csv(dst / "eval" / ev.name / "traces.csv.gz", index=False, float_format="%.5g",
                                compression={"method": "gzip", "mtime": 0})  # same bytes when collected again


def render_all(runs: Path, out: Path, seconds: float) -> None:
    """One GIF per seed-1 policy of the tables and per evaluated MPC cell; skips GIFs newer than
    their policy. Runs trained on other physics (the motor-physics cells) get none: they are
    the report's motor_physics table, not its media."""
    jobs = []
    for run in sorted(runs.glob("*_*_*/seed1")):
        if parse_run_name(run.parent.name) is None:
            continue
        task, terrain, controller = parse_run_name(run.parent.name)
        policy = run / "policy.pt"
        if policy.exists():
            jobs.append((run.parent.name, ["--checkpoint", str(policy)], policy.stat().st_mtime))
        elif not controller_trainable(controller) and (run / "eval").exists():
            jobs.append((run.parent.name, [], 0.0))
    for name, extra, mtime in jobs:
        task, terrain, controller = name.split("_", 2)
        gif = out / f"{name}.gif"
        if gif.exists() and gif.stat().st_mtime > mtime:
            continue
        argv = [sys.executable, "-m", "experiments.render", "--task", task, "--terrain", terrain,
                "--controller", controller, "--out", str(gif), "--seconds", str(seconds), *extra]
        if task == "velocity":
            argv += ["--command", "1.0", "0.0", "0.0"]
        subprocess.run(argv, cwd=ROOT, check=True)


def run_stage(argv: list[str], cwd: Path, env: dict | None = None) -> int:
    """Run one stage's command and return its exit status. An interrupt (Ctrl-C, SIGTERM) is
    passed on to it and waited for (interrupts.ForwardToChildren), so a training saves its last
    iteration before it exits; then 130. (subprocess.run would kill it 0.25 s after Ctrl-C.)"""
    from a1_softmix.interrupts import ForwardToChildren

    forward = ForwardToChildren()
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    p = subprocess.Popen(argv, cwd=cwd, env=env)
    forward.install()
    try:
        rc = p.wait()
    finally:
        for sig, handler in old.items():
            signal.signal(sig, handler)
    return 130 if forward.fired else rc


def _fmt(seconds: float) -> str:
    m, s = divmod(int(seconds), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}"


def main(argv: list[str]) -> int:
    unknown = [a for a in argv if a.split("=", 1)[0] not in ("scale", "out", "settings") or "=" not in a]
    if unknown:
        print(f"error: {unknown[0]}: unknown argument; allowed: scale=paper|smoke, out=<dir>, "
              f"settings=<a,b of {','.join(CHOICES)}>", file=sys.stderr)
        return 2
    opts = dict(a.split("=", 1) for a in argv)
    scale = opts.get("scale", "paper")
    if scale not in ("paper", "smoke"):
        print(f"error: scale={scale}: allowed: paper, smoke", file=sys.stderr)
        return 2
    chosen = tuple(x for x in opts.get("settings", "").split(",") if x) or CHOICES
    bad = [x for x in chosen if x not in CHOICES]
    if bad:
        print(f"error: settings={opts['settings']}: {bad[0]!r} is no setting; allowed: {', '.join(CHOICES)} "
              f"(experiments/plan.py SETTINGS, and its open questions)", file=sys.stderr)
        return 2
    out = Path(opts.get("out", ROOT / "results" if scale == "paper" else SMOKE_DIR / "results")).resolve()
    cwd = work_dir(scale)
    cwd.mkdir(parents=True, exist_ok=True)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]))
    if scale != "paper":
        print(SMOKE_BANNER, flush=True)
    plan = stages(scale, out, chosen)
    total = sum(st.cost for st in plan)
    done_cost, t0 = 0.0, time.time()
    for i, st in enumerate(plan, 1):
        elapsed = time.time() - t0
        eta = elapsed / done_cost * (total - done_cost) if done_cost else float("nan")
        eta_s = _fmt(eta) if done_cost else "estimating"
        print(f"[reproduce {i}/{len(plan)}] {st.name}  (elapsed {_fmt(elapsed)}, ETA {eta_s})", flush=True)
        if st.argv[0] == "collect":
            collect(Path(st.argv[1]), Path(st.argv[2]))
        elif st.argv[0] == "gifs":
            render_all(Path(st.argv[1]), Path(st.argv[2]), float(st.argv[3]))
        else:
            rc = run_stage([sys.executable, *st.argv], cwd, env)
            if rc == 130:
                print(f"[reproduce] interrupted in stage {i}/{len(plan)} ({st.name}): its trainings saved their last"
                      " iteration; run the same command again to go on", file=sys.stderr)
                return rc
            if rc != 0:
                print(f"[reproduce] stage failed (exit {rc}): {' '.join(st.argv)}; "
                      "fix it and run again: finished work is kept", file=sys.stderr)
                return rc
        done_cost += st.cost
    print(f"[reproduce] done in {_fmt(time.time() - t0)}: {out}"
          + ("" if scale == "paper" else " (a pipeline check: no verdicts)"))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
