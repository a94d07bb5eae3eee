"""results/README.md, one page: the verdict, the claims table, Tables III and IV, the setup, the
figures; and the files it links beside it: runs.md (every training run and evaluation with its
commit, the provenance the page rests on), claims.md, sanity.md, progress.md."""

from __future__ import annotations

from pathlib import Path

import pandas as pd

from . import marks
from .commands import eval_command, training_command
from .runs import machine_wall_s, wall_s
from .claims import FROM_TRAINING, METHOD
from .tables import CI_NOTE, T3_RATIOS, T4_RATIOS, extra_markdown
from .text import MISSING, fmt, md_table, run_label, short_commit
from .weights import W_POS, W_TAU


def _sanity_cell(r: dict) -> str:
    """One evaluation's sanity column: '—' without figures, 'ok', or '† bound value > limit, ...'."""
    if not r.get("has_sanity"):
        return MISSING
    broken = r.get("sanity_broken") or []
    if not broken:
        return "ok"
    return marks.MARK + " " + ", ".join(
        f"{k} {fmt(r.get(k, float('nan')))} > {marks.BOUNDS[k]:g}" if k in marks.BOUNDS else k for k in broken)


def session_commits(summary: dict) -> list[str]:
    """The commits one training ran at, a resumed run's every session in order (commits_all_sessions;
    the last session's commit where a summary.json predates it)."""
    sessions = summary.get("commits_all_sessions")
    got = sessions if isinstance(sessions, list) and sessions else [summary.get("commit")]
    return [c for c in got if isinstance(c, str) and c]


def runs_markdown(summaries: pd.DataFrame, metrics: pd.DataFrame) -> str:
    out = []
    if not summaries.empty:
        rows = []
        summaries = summaries.assign(_wall_s=wall_s(summaries))
        for r in summaries.sort_values(["task", "terrain", "controller", "seed"]).to_dict("records"):
            rows.append([run_label(r["task"], r["terrain"], r["controller"]), str(r["seed"]),
                         str(r.get("scale", "n/a")), str(r.get("num_envs", "n/a")),
                         str(r.get("iterations", "n/a")), fmt(r["_wall_s"], 1),
                         fmt(r.get("final_mean_reward")), ", ".join(session_commits(r)) or "n/a",
                         f"`{training_command(r)}`" if isinstance(r.get("command"), str) else MISSING])
        out.append("Training runs (summary.json; wall time summed over every session of the run, resumes included):\n\n"
                   + md_table(["run", "seed", "scale", "robots", "iterations", "wall [s]", "final mean reward",
                               "commits (every session)", "command"], rows))
    else:
        out.append("No training run has a summary.json.\n")
    if not metrics.empty:
        rows = []
        for r in metrics.sort_values(["task", "terrain", "controller", "seed", "tag"]).to_dict("records"):
            speed = r.get("real_speed_m_s")
            rows.append([run_label(r["task"], r["terrain"], r["controller"]), str(r["seed"]), r["tag"],
                         str(r.get("num_episodes", "n/a")), fmt(r.get("episode_s"), 1),
                         str(r.get("eval_seed", "n/a")), fmt(r.get("mean_return"), 2), fmt(r.get("fall_rate")),
                         fmt(r.get("mean_vx")), fmt(speed) if r.get("has_sanity") and speed is not None else MISSING,
                         fmt(r.get("vx_rmse")), _sanity_cell(r), fmt(r.get("wall_s"), 1),
                         str(r.get("commit", "n/a")), f"`{eval_command(r)}`"])
        out.append("\nEvaluations (metrics.json; protocol none = plain, no_torque = torque path removed; real speed"
                   " and sanity from the physics sanity figures, — where the metrics.json predates them):\n\n"
                   + md_table(["run", "seed", "protocol", "episodes", "episode [s]", "eval seed", "mean return",
                               "fall rate", "mean vx [m/s]", "real speed [m/s]", "vx RMSE [m/s]", "sanity",
                               "wall [s]", "commit", "command"], rows))
    else:
        out.append("\nNo evaluation has a metrics.json.\n")
    return "\n".join(out)


def final_weights_markdown(fw: pd.DataFrame) -> str:
    if fw.empty:
        return "No weights.csv with data.\n"
    rows = []
    for r in fw.to_dict("records"):
        rows.append([run_label(r["task"], r["terrain"], r["controller"]), str(r["seed"]), str(r["last_env_step"]),
                     fmt(r.get(W_POS, float("nan"))), fmt(r.get(W_TAU, float("nan")))])
    return md_table(["run", "seed", "last env step", "final w_pos", "final w_tau"], rows)


def _marked(r: dict, c: str) -> str:
    return f" {marks.MARK}" if marks.is_marked(r.get(f"{c}_sanity")) else ""


def disagreements(t3: pd.DataFrame, t4: pd.DataFrame, claims: list[tuple[str, str, str]]) -> list[str]:
    """The unit-free ratios beside the paper's (absolute returns are not comparable: the paper
    gives no units), and every claim our runs do not support or whose means point elsewhere."""
    out = []
    for name, t, ratios in (("Table III", t3, T3_RATIOS), ("Table IV", t4, T4_RATIOS)):
        for terrain, r in t.to_dict("index").items():
            for q in ratios:
                if not isinstance(r[q], str):
                    marked = "".join(sorted({_marked(r, c) for c in q.split("_over_")}))
                    out.append(f"{name} {terrain} {q.replace('_over_', '/')}: {r[q]:.3f} vs the paper's "
                               f"{r[q + '_paper']:.3f}{marked}")
    for num, title, verdict in claims:
        if verdict.startswith("not supported"):
            out.append(f"claim ({num}) \"{title}\" is not supported by our runs")
        elif "go against" in verdict or "partly agree" in verdict:
            out.append(f"claim ({num}) \"{title}\": {verdict}")
    return out


def sanity_markdown(metrics: pd.DataFrame) -> str:
    """Every evaluation that breaks a physics sanity bound, and how many predate the figures."""
    if metrics.empty:
        return "No evaluation to check.\n"
    lines = []
    for r in metrics.sort_values(["task", "terrain", "controller", "seed", "tag"]).to_dict("records"):
        if r.get("has_sanity") and r.get("sanity_broken"):
            lines.append(f"- {run_label(r['task'], r['terrain'], r['controller'])}, seed {r['seed']}, "
                         f"eval/{r['tag']} (eval seed {r.get('eval_seed', 'n/a')}): {_sanity_cell(r)}")
    checked = int(metrics["has_sanity"].sum())
    old = len(metrics) - checked
    head = (f"Bounds (a1_softmix.sanity.BOUNDS): "
            + ", ".join(f"{k} <= {v:g}" for k, v in marks.BOUNDS.items())
            + f". {checked} of {len(metrics)} evaluations carry the figures"
            + (f"; {old} predate them (— in the tables, not marked)" if old else "") + ". ")
    head += (f"{len(lines)} break a bound ({marks.MARK} in the tables and claims):" if lines
             else "None of those breaks a bound.")
    ratio = pd.to_numeric(metrics.get("joint_speed_ratio_p99", pd.Series(dtype=float)), errors="coerce").dropna()
    at_clamp = int((ratio >= 0.99).sum())
    tail = ("" if not at_clamp else
            f"\nIn {at_clamp} of {len(ratio)} evaluations with the figure the fastest joint's p99 speed is at its"
            " limit (joint_speed_ratio_p99 >= 0.99): PyBullet clamps every joint at the actuator's smallest speed"
            " limit, so under that actuator the joint-speed bound cannot break; it says the policies use the"
            " motors' full speed, and guards actuator models whose clamp lies above the A1's 21 rad/s.\n")
    return head + "\n" + ("\n" + "\n".join(lines) + "\n" if lines else "") + tail


def run_commits(summaries: pd.DataFrame, metrics: pd.DataFrame) -> list[str]:
    """Every commit a number rests on: each session of every training (commits_all_sessions,
    or the last session's commit where a summary.json predates it) and every evaluation."""
    out = set()
    for r in summaries.to_dict("records") if not summaries.empty else []:
        out.update(session_commits(r))
    out.update(str(c) for c in metrics.get("commit", pd.Series(dtype=str)).dropna())
    return sorted(out)


def machine_hours(summaries: pd.DataFrame) -> float:
    """Hours the machine spent on the trainings (runs.machine_wall_s summed)."""
    return float(machine_wall_s(summaries).sum() / 3600)


def _media(out: Path) -> list[str]:
    """The GIFs and exported seed-1 policies beside the page (what make reproduce's last stages write)."""
    gifs = sorted((out / "gifs").glob("*.gif")) if (out / "gifs").is_dir() else []
    policies = sorted((out / "runs").glob("*/seed1/policy.pt")) if (out / "runs").is_dir() else []
    if not gifs and not policies:
        return []
    lines = ["## Policies and GIFs", "",
             "Each seed-1 policy as exported at the end of its training, in two formats: `policy.pt`"
             " (rsl-rl's TorchScript export of the actor) and `policy.onnx` (the same actor for onnxruntime,"
             " its observation and action layout in the metadata; checked to 1e-5 against the actor when"
             " written). `python -m a1_softmix.evaluate checkpoint=<either path>` replays it. Beside it a GIF"
             " (`python -m experiments.render`, 4 s at paper scale, seed 0); the MPC has no policy to"
             " export, only its GIF:", ""]
    names = sorted({p.stem for p in gifs} | {p.parent.parent.name for p in policies})

    def files(n: str) -> str:
        got = [f"[{f}](runs/{n}/seed1/{f})" for f in ("policy.pt", "policy.onnx") if (out / "runs" / n / "seed1" / f).exists()]
        return " · ".join(got) or "—"

    rows = [[n.replace("_", " / ", 2), files(n),
             f"![{n}](gifs/{n}.gif)" if (out / "gifs" / f"{n}.gif").exists() else "—"] for n in names]
    return lines + [md_table(["run", "exported policy", "GIF"], rows)]


def report_command(runs_root: Path, out: Path, legacy_root: Path | None = None, scale: str = "paper") -> str:
    """The command line that makes the report from these arguments, as the pages name it."""
    return " ".join(["python -m experiments.report", f"--runs {runs_root}", f"--out {out}",
                     *([f"--legacy {legacy_root}"] if legacy_root is not None else []),
                     *([f"--scale {scale}"] if scale != "paper" else [])])


def _scales(summaries: pd.DataFrame) -> list[str]:
    return sorted({str(s) for s in summaries.get("scale", pd.Series(dtype=str)).dropna()})


def _sizes(frame: pd.DataFrame, a: str, b: str, unit: str) -> str:
    """'256 robots × 2000 iterations' from the distinct (a, b) pairs of frame's rows."""
    if a not in frame or b not in frame:
        return "n/a"
    pairs = sorted({(int(x), float(y)) for x, y in frame[[a, b]].dropna().itertuples(index=False)})
    return ", ".join(f"{x} robots × {y:g} {unit}" for x, y in pairs) or "n/a"


def provenance(command: str, summaries: pd.DataFrame, metrics: pd.DataFrame) -> str:
    """The line under each table file: the command, the scale and where each seed's commit is."""
    return (f"Made by `{command}` from the run files; scale {', '.join(_scales(summaries)) or 'n/a'} (trainings of "
            f"{_sizes(summaries, 'num_envs', 'iterations', 'iterations')}; evaluations of "
            f"{_sizes(metrics, 'num_episodes', 'episode_s', 's')}). Each evaluation's training or eval seed and "
            "commit: the per-seed table; every training session's commit: runs.md.")


def write_runs_md(out: Path, command: str, summaries, metrics, fw, others=()) -> str:
    """results/runs.md: every run and evaluation the page's numbers come from, and the final weights.
    command: the report command that made it (`report_command`); others: (setting, its
    summaries, its metrics) of every other setting of experiments/plan.py, each a section."""
    text = "\n".join([
        "# Runs and evaluations behind results/README.md",
        "",
        f"Made by `{command}` from the run files only.",
        "",
        runs_markdown(summaries, metrics),
        "",
        "Final training weights (mean of the last 10% of weights.csv rows; w_pos = joint-position vs IK"
        " weight, w_tau = direct-torque vs PD weight):",
        "",
        final_weights_markdown(fw),
        *[f"\n## Runs of the `{name}` setting (experiments/plan.py SETTINGS)\n\n" + runs_markdown(s, m)
          for name, s, m in others if not m.empty],
    ]) + "\n"
    (out / "runs.md").write_text(text)
    return text


CHECK_BANNER = ("> **Pipeline check, not evidence.** This page was made at scale {scale} ({sizes}): it shows"
                " that every stage of `make reproduce` runs end to end. Its numbers say nothing about the"
                " paper, so no claim gets a verdict here; the results are in results/README.md.")


def is_pipeline_check(scale: str, summaries: pd.DataFrame) -> bool:
    """A report of smoke-scale runs (by --scale, or by every training's summary.json) is a
    pipeline check: it carries the banner and no claim verdicts."""
    scales = set(_scales(summaries))
    return scale == "smoke" or (bool(scales) and scales <= {"smoke"})


def banner(scale: str, summaries: pd.DataFrame, metrics: pd.DataFrame) -> str:
    return CHECK_BANNER.format(scale=scale, sizes=f"trainings of {_sizes(summaries, 'num_envs', 'iterations', 'iterations')};"
                                                  f" evaluations of {_sizes(metrics, 'num_episodes', 'episode_s', 's')}")


def write_claims_md(out: Path, command: str, claims, t3: pd.DataFrame, t4: pd.DataFrame,
                    others: dict | None = None, engines_md: str = "", robust_rows=(), robust_label: str = "") -> str:
    """results/claims.md: how the verdicts are decided, each claim's comparisons in full (the
    tables', then each other evidence set's: ``others``, evidence.EvidenceSet -> claims), the
    tables' policies' verdicts in MuJoCo (``engines_md``), and where ours disagrees with the paper:
    the tables' claims and the robust verdicts (``robust_rows`` of evidence.answer, of the setting
    ``robust_label``)."""
    lines = ["# The paper's claims: every comparison", "", f"Made by `{command}` from the run files only.", "",
             METHOD, "", "## (a) The tables: PyBullet, a1_motor", ""]
    lines += [f"{num}. **{title}: {verdict}.** {text}." for num, title, verdict, text in claims]
    for ev, found in (others or {}).items():
        lines += ["", f"## {ev.label}", ""]
        lines += [f"{num}. **{title}: {verdict}{' (from training: the same in every engine)' if num in FROM_TRAINING else ''}.**"
                  f" {text}." for num, title, verdict, text in found]
    if engines_md:
        lines += ["", "## The tables' policies in MuJoCo", "",
                  "Which of the tables' verdicts hold when the same policies run in MuJoCo (claims 3 and 4 rest on"
                  " training weights and PyBullet traces, not recomputed):", "", engines_md.rstrip("\n")]
    lines += ["", "## Where ours disagrees with the paper", "",
              "The unit-free ratios beside the paper's (its returns have no stated units), and every claim"
              " our runs do not support or whose means do not all point the paper's way.", ""]
    dis = disagreements(t3, t4, [(c[0], c[1], c[2]) for c in claims])
    listed = {num for num, _, r, _ in robust_rows if r.startswith(("not supported", "depends"))}
    dis += [f"claim ({num}) \"{title}\" under {robust_label}: {r} (the robust verdict)"
            for num, title, r, _ in robust_rows if num in listed]
    # an unclear robust verdict hides which way each engine's means point: say it where they do not all agree
    dis += [f"claim ({num}) \"{title}\" in {ev.label}: {v}" for ev, found in (others or {}).items()
            for num, title, v, *_ in found if num not in listed and ("go against" in v or "partly agree" in v)]
    lines += [f"- {d}" for d in dis] if dis else ["- nothing measured to compare."]
    text = "\n".join(lines) + "\n"
    (out / "claims.md").write_text(text)
    return text


def write_sanity_md(out: Path, command: str, metrics: pd.DataFrame, others=()) -> str:
    """results/sanity.md: every evaluation that breaks a physics sanity bound, the tables' first,
    then each other evidence set's (``others``: (label, its metrics frame))."""
    text = ("# Physics sanity of every evaluation\n\n" f"Made by `{command}` from the run files only.\n\n"
            + sanity_markdown(metrics)
            + "".join(f"\n## {label}\n\n{sanity_markdown(m)}" for label, m in others))
    (out / "sanity.md").write_text(text)
    return text


def write_progress_md(out: Path, command: str, progress_md: str) -> str:
    """results/progress.md: which cell has which seed in which state (the plan of experiments/plan.py)."""
    text = f"# Progress of the plan\n\nMade by `{command}` from the run files only.\n\n{progress_md}"
    (out / "progress.md").write_text(text)
    return text


def _broken(metrics: pd.DataFrame) -> pd.DataFrame:
    return metrics[metrics["has_sanity"] & metrics["sanity_broken"].map(bool)] if not metrics.empty else metrics


def _sanity_line(metrics: pd.DataFrame, others=()) -> str:
    """How many evaluations break a bound: the tables' (with their cells), then each other
    evidence set's (``others``: (label, its metrics frame))."""
    if metrics.empty and not any(len(m) for _, m in others):
        return "No evaluation to check."
    broken = _broken(metrics)
    cells = sorted({run_label(r.task, r.terrain, r.controller) for r in broken.itertuples()})
    rest = "".join(f"; {label}: {len(_broken(m))} of {len(m)}" for label, m in others if len(m))
    return (f"{len(broken)} of {len(metrics)} evaluations of the tables {'breaks' if len(broken) == 1 else 'break'}"
            " a physics sanity bound" + (f" ({marks.MARK}; cells: {', '.join(cells)})" if cells else "")
            + rest + ": [sanity.md](sanity.md) lists each.")


def trained_in_mujoco_section(trained: str) -> str:
    """The cells trained on MuJoCo under the tables' actuator (sim_to_sim.trained_in_mujoco_markdown),
    as a section of motor_physics.md."""
    return "\n".join(["## The other way round: trained on MuJoCo", "",
                      "Cells trained on MuJoCo under the tables' actuator, then evaluated on the protocol in MuJoCo"
                      " and in PyBullet, MuJoCo → PyBullet; beside them the same cell trained on PyBullet (its"
                      " PyBullet return, mean over seeds):", "", trained,
                      "Trained with `python -m a1_softmix.train +task=<task> terrain=<terrain> controller=<c>"
                      " env.sim.engine=mujoco` (paper scale, the seeds shown; not a make reproduce stage), evaluated"
                      " with `python -m a1_softmix.evaluate` and the same overrides (eval/none) and with"
                      " `checkpoint=<run>/seed<s>/policy.pt env.sim.engine=pybullet` (eval/none_pybullet).", ""])


def write_readme(out: Path, command: str, summaries, metrics, t3, t4, figures: dict, claims,
                 extra: pd.DataFrame | None = None, progress_md: str | None = None, fw: pd.DataFrame | None = None,
                 contact: dict | None = None, scale: str = "paper", motor: str = "", trained: str = "",
                 robust: tuple[str, str] | None = None, others=(), beyond: str = "",
                 open_trained: tuple[int, int] = (0, 0), beside: dict | None = None) -> str:
    """results/README.md on one page: the verdict and the claims table first, then Tables III
    and IV (one row per cell), the figures and the media; the detail sits in the files it links:
    ``beside``: another setting's figures, name -> (made, caption), each made one shown on the
    line of the tables' figure it repeats (fig3_w_pos_<setting>.png beside fig3_w_pos.png);
    the table .md files (per seed, sanity, commits), claims.md, sanity.md, progress.md, runs.md.
    A pipeline check (``is_pipeline_check``) gets the banner instead of verdicts."""
    from . import summary as S
    from .sim_to_sim import sim_to_sim_markdown

    check = is_pipeline_check(scale, summaries)
    fw = fw if fw is not None else pd.DataFrame()
    scales = _scales(summaries)
    seeds = sorted({int(s) for s in pd.concat([summaries.get("seed", pd.Series(dtype=int)),
                                                metrics.get("seed", pd.Series(dtype=int))]).dropna()})
    commits = run_commits(summaries, metrics)
    run_cpus = sorted({int(c) for c in summaries.get("cpu_count", pd.Series(dtype=float)).dropna()})
    wall = wall_s(summaries).dropna()
    lines = ["# Results", ""]
    if check:
        lines += [banner(scale, summaries, metrics), ""]
    else:
        lines += [f"**{robust[1]}**" if robust else "", "",
                  "The tables (PyBullet, the idealised a1_motor, 3 seeds): " + S.verdict_sentence(claims)[0].lower()
                  + S.verdict_sentence(claims)[1:], ""]
    lines += [f"Made by `{command}` from the run files only. Every run and evaluation with its commit:"
              " [runs.md](runs.md)" + ("; how the results came about: [STATUS.md](STATUS.md)."
                                       if (out / "STATUS.md").exists() or not check else "."), ""]
    if not check:
        lines += ["## The paper's claims", "",
                  S.claims_markdown(claims, metrics, fw, contact),
                  "Each verdict rests on 95% t intervals over seeds (supported: the interval lies on the paper's"
                  " side of no effect; not supported: on the other side; unclear: it straddles it, or one seed;"
                  " a claim is not supported if any one of its comparisons is, supported only if all are)."
                  " Every comparison with its interval, and the method: [claims.md](claims.md).", ""]
        if robust:
            lines += ["The same rules on each evidence set (experiments/plan.py SETTINGS); robust: the verdict the"
                      " motor-physics policies get in both engines, else what each engine says:", "", robust[0]]
    lines += ["## Table III: velocity tracking", "",
              *(["Ours: the tables' setting (a); then each other evidence set, its seed mean ± 95% interval,"
                 " fall rate and real speed [m/s]:", ""] if others else []),
              S.table3_narrow(metrics, paper=not check, others=others),
              "Per seed, the tracking errors, sanity and commits: [table3.md](table3.md).", "",
              "## Table IV: dash on flat ground", "", S.table4_narrow(metrics, paper=not check, others=others),
              "Per seed, net speed, sanity and commits: [table4.md](table4.md).", ""]
    s2s = sim_to_sim_markdown(metrics)
    if s2s:
        lines += ["## Sim-to-sim: the same policies in MuJoCo", "",
                  "Every policy and the MPC evaluated again on the same protocol in MuJoCo (docs/engines.md),"
                  " PyBullet → MuJoCo, means over the seeds evaluated in both; the fastest joint is PyBullet's"
                  " clamped speed and the speed MuJoCo integrated before its clamp:", "", s2s,
                  "Made by make reproduce's MuJoCo stages: each evaluation command of Tables III-IV, the"
                  " ablations, the baselines and the MPC with `env.sim.engine=mujoco` (for example"
                  " `python -m a1_softmix.evaluate -m +experiment=table3 seed=1,2,3 env.sim.engine=mujoco"
                  " eval.trained_engine=pybullet`),"
                  f" at scale {', '.join(scales) or 'n/a'} (the protocol's robots, episode and eval seeds);"
                  " each evaluation's folder (eval/<tag>_mujoco) and commit: [runs.md](runs.md).", ""]
        if not check:
            lines += ["Which of the tables' verdicts hold in MuJoCo: [claims.md](claims.md).", ""]
    if trained:
        lines += ["Cells trained on MuJoCo under the tables' actuator, then evaluated in both engines:"
                  " [motor_physics.md](motor_physics.md#the-other-way-round-trained-on-mujoco).", ""]
    if motor:
        lines += ["## The A1's motors as physics", "", motor,
                  "Trained and evaluated by make reproduce's stages of the motor_physics setting (experiments/plan.py"
                  " SETTINGS: `python -m a1_softmix.train +task=<task> terrain=flat controller=<c>"
                  " env.sim.engine=mujoco actuator=a1_dc_motor`, seed 1 shown, paper scale; then `python -m"
                  " a1_softmix.evaluate` with the same overrides, and with `env.sim.engine=pybullet"
                  " eval.trained_engine=mujoco` into eval/none_pybullet); a run still training shows its stashed"
                  " iteration (in_progress/<run>/seed<N>/RESUME.md names its commits). What each seed-1 cell is,"
                  " with its training and evaluation commits: [motor_physics.md](motor_physics.md); every seed's:"
                  " [runs.md](runs.md).", ""]
    if beyond:
        lines += ["## Beyond the paper: the dash on another floor", "",
                  "A setting that tests the physics, not the method (experiments/plan.py SETTINGS, `table=False`):"
                  " the dash cells under the motor physics on μ 0.8 at the toe (`terrain.friction=1.6`, MuJoCo"
                  " Menagerie's A1 foot) beside the same cells on the paper's μ 5, each evaluated in both engines"
                  " (`make reproduce SETTINGS=motor_physics_mu0.8`):", "", beyond]
    if (out / "open_questions.md").exists():
        done, planned = open_trained
        lines += ["The paper's open questions (a fourth controller, more controllers against network size, depth per"
                  " controller) and"
                  f" the weight granularity, three seeds an arm under the motor physics ({done} of {planned} trainings"
                  " done): [open_questions.md](open_questions.md).", ""]
    if extra is not None and not extra.empty:
        lines += ["## Beyond the paper's tables", "", "Other controllers on the same protocol (no paper numbers to compare):", "",
                  extra_markdown(extra).split("\n\n", 1)[1].rstrip("\n") + "\n",
                  "Per seed: [table_extra.md](table_extra.md).", ""]
    if not check:
        lines += ["Returns are the sum over one 20 s evaluation episode of reward × policy step (0.02 s); the"
                  " paper gives no units, episode length or time step, so only the unit-free ratios compare"
                  " directly:", "", S.ratios_markdown(t3, t4)]
    lines += [CI_NOTE, "",
              f"{marks.MARK} the policy breaks a physics sanity bound in some seed (a1_softmix.sanity: "
              + ", ".join(f"{k} <= {v:g}" for k, v in marks.BOUNDS.items())
              + "): its numbers do not describe a gait a real A1 could run. " + _sanity_line(metrics, others), ""]
    lines += ["## Setup", "",
              f"- Scale: {', '.join(scales) or 'n/a'}; seeds: {', '.join(map(str, seeds)) or 'n/a'}"
              + ("; which cell has which, and what is left: [progress.md](progress.md)." if progress_md else "."),
              f"- Commits: {len(commits)} (every training session and evaluation), each beside its run in [runs.md](runs.md)"
              + (" (`-dirty`: trained with uncommitted changes, whose diff the run's git/ folder under runs/ keeps)."
                 if any("dirty" in c for c in commits) else "."),
              f"- Machine: {', '.join(map(str, run_cpus))} CPU cores (summary.json `cpu_count` of the trainings)."
              if run_cpus else "- Machine: n/a (no summary.json records it).",
              f"- Training wall time: {wall.sum() / 3600:.1f} h summed over {len(wall)} runs"
              f" ({wall.min() / 60:.0f}-{wall.max() / 60:.0f} min each; summary.json, resumes included);"
              f" {machine_hours(summaries):.1f} h of the machine, counting a run trained with one worker beside"
              " another training as half."
              if len(wall) else "- Training wall time: n/a (no summary.json).",
              "", "## Figures", ""]
    for name, (ok, caption) in figures.items():
        twin = [f" ![{cap}]({n})" for n, (made, cap) in (beside or {}).items()
                if made and n.startswith(name.removesuffix(".png") + "_")]
        lines.append((f"![{caption}]({name})" if ok else f"- {name}: not produced ({caption}).") + "".join(twin) + "\n")
    lines += ["Final training weights per run: [runs.md](runs.md).", "", *_media(out)]
    text = "\n".join(lines).rstrip("\n") + "\n"
    (out / "README.md").write_text(text)
    return text
