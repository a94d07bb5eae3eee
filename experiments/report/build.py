"""The whole report: load the runs, write the tables, the figures and the README, print the verdicts
(none for a pipeline check: smoke-scale runs)."""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from experiments.plan import SEEDS

from . import claims as C
from .motor_physics import MOTOR_INTRO, motor_physics_markdown, motor_physics_rows
from .sim_to_sim import claims_engines_markdown, trained_in_mujoco_markdown, trained_in_mujoco_rows
from . import evidence as E
from .beyond import beyond_markdown, beyond_rows
from .open_questions import trained as open_trained, write_open_questions
from . import figures as F
from . import legacy as L
from . import marks
from experiments import plan

from .progress import progress, progress_markdown
from .readme import (banner, is_pipeline_check, provenance, report_command, trained_in_mujoco_section, write_claims_md,
                     write_progress_md,
                     write_readme, write_runs_md, write_sanity_md)
from .runs import load_all_traces, load_metrics, load_summaries, load_training, load_weights, seed_table
from .tables import (extra_markdown, make_extra_table, make_table3, make_table4, seeds3, seeds4, seeds_extra,
                     table3_markdown,
                     table4_markdown, write_table)
from .weights import final_weights


def build(runs_root: Path, out: Path, legacy_root: Path | None = None, scale: str = "paper") -> dict:
    """scale: the plan the progress section counts against (experiments/plan.py)."""
    out.mkdir(parents=True, exist_ok=True)
    summaries, metrics, weights = load_summaries(runs_root), load_metrics(runs_root), load_weights(runs_root)
    command = report_command(runs_root, out, legacy_root, scale)
    check = is_pipeline_check(scale, summaries)
    if check:
        print(banner(scale, summaries, metrics).replace("> ", "", 1).replace("**", ""))
    prov = provenance(command, summaries, metrics)
    t3, t4 = make_table3(metrics), make_table4(metrics)
    write_table(t3, table3_markdown(t3, metrics), out / "table3", seeds3(metrics), prov)
    write_table(t4, table4_markdown(t4, metrics), out / "table4", seeds4(metrics), prov)
    extra = make_extra_table(metrics)
    if not extra.empty:
        write_table(extra, extra_markdown(extra, metrics), out / "table_extra", seeds_extra(metrics), prov)
    fw = final_weights(weights)
    legacy = load_summaries(legacy_root) if legacy_root is not None else pd.DataFrame()
    tr_all = load_all_traces(runs_root, "dash", "flat", "proposed", "none")
    tr_none = tr_all[min(tr_all)] if tr_all else None
    seed = int(tr_none.seed.iloc[0]) if tr_none is not None else None
    abl_all = load_all_traces(runs_root, "dash", "flat", "proposed", "no_torque")

    figures = {}
    of_seed = (f" (training seed {seed}, the lowest with traces" + _beside(tr_all) + ")") if seed is not None else ""
    specs = [
        ("fig_tables.png", lambda p: F.plot_tables(metrics, t3, t4, p),
         "Tables III-IV at a glance: returns per seed with their 95% interval, and the ratios beside the paper's",
         "no evaluation with a metrics.json"),
        ("fig3_w_pos.png", lambda p: F.plot_w_pos(weights, p), "w_pos over training",
         "no weights.csv with a joint_position column"),
        ("fig4_w_tau.png", lambda p: F.plot_w_tau(weights, p), "w_tau over training",
         "no proposed weights.csv with a torque column"),
        ("fig5_dash_torque_weight_contacts.png", lambda p: F.plot_torque_contacts(tr_none, p, by_seed=tr_all),
         "dash torque weight and foot contacts" + of_seed, "no dash/flat/proposed eval/none traces.csv"),
        ("fig6_no_torque_ablation.png", lambda p: F.plot_no_torque(tr_all, abl_all, p),
         "dash with vs without the torque path" + _of_seeds(tr_all, abl_all),
         "needs dash/flat/proposed traces of eval/none and eval/no_torque"),
        ("fig_action_std.png", lambda p: F.plot_action_std(load_training(runs_root), legacy, p),
         "exploration std over training, beside the earlier runs' final std", "no training.csv"),
    ]
    for name, fn, caption, missing in specs:
        ok = fn(out / name)
        figures[name] = (ok, caption if ok else missing)
        print(f"{'wrote' if ok else 'skipped'} {out / name}" + ("" if ok else f": {missing}"))
    setting_figures = {name: _setting_figures(runs_root, out, name) for name, st in plan.SETTINGS.items()
                       if st.table and name != "tables"}

    # every evidence set's claims, the tables' included, by one path (evidence.claims_of: its
    # engine's evaluations only); the contact statistics are the figure caption's
    by_set = {ev: E.claims_of(runs_root, ev) for ev in E.evidence_sets()}
    claims = next(c for ev, c in by_set.items() if ev.setting == "tables")
    _, _, stats4 = C.claim_contact(tr_all, marks.mark(seed_table(metrics, "dash", "flat", "proposed")))
    robust_rows = E.answer(by_set)
    write_runs_md(out, command, summaries, metrics, fw,
                  [(n, load_summaries(runs_root, n), load_metrics(runs_root, n)) for n in plan.SETTINGS if n != "tables"])
    write_open_questions(runs_root, out, command)
    others = [(ev.label, E.view(runs_root, ev)) for ev in by_set if ev.setting != "tables"]
    write_sanity_md(out, command, metrics, others)
    prog = progress(metrics, runs_root, out / "in_progress", scale, tuple(plan.SETTINGS))
    open_done = open_trained(runs_root, scale)
    prog_md = progress_markdown(prog, scale, summaries, {n: load_summaries(runs_root, n) for n in plan.SETTINGS
                                                         if n != "tables"}, open_done)
    name = plan.answer_setting()
    mine = prog[(prog.setting == name) & (prog.seed_kind == "seed")]
    robust = (E.evidence_markdown(by_set, robust_rows),
              E.robust_sentence(robust_rows, f"{int((mine.state == 'evaluated').sum())} of its {len(mine)} planned"
                                             f" trainings evaluated (progress.md)"))
    write_progress_md(out, command, prog_md)
    if check:
        (out / "claims.md").unlink(missing_ok=True)  # a pipeline check has no verdicts to keep
    else:
        write_claims_md(out, command, claims, t3, t4, {ev: c for ev, c in by_set.items() if ev.setting != "tables"},
                        claims_engines_markdown(claims, metrics), robust_rows, plan.answer_setting())
    trained = trained_in_mujoco_markdown(trained_in_mujoco_rows(runs_root, metrics))
    motor_rows = motor_physics_rows(runs_root, out / "in_progress")
    motor = motor_physics_markdown(motor_rows)
    figs = setting_figures.get("motor_physics", {})
    if motor:
        (out / "motor_physics.md").write_text(
            "# The A1's motors as physics\n\n" + MOTOR_INTRO + "\n\n" + motor
            + ("\n## Figures 3-6 under motor_physics (trained on MuJoCo; traces of its MuJoCo evaluations)\n\n"
               "Shown beside the tables' figures in [README.md](README.md); bands over the seeds trained so far.\n\n"
               + "".join(f"![{cap}]({n})\n\n" if ok else f"- {n}: not produced ({cap}).\n" for n, (ok, cap) in figs.items())
               if figs else "") + ("\n" + trained_in_mujoco_section(trained) if trained else "")
            + f"\nMade by `{command}`.\n")
    write_readme(out, command, summaries, metrics, t3, t4, figures, claims, extra, prog_md, fw=fw, contact=stats4,
                 scale=scale, motor=motor and motor_physics_markdown(motor_rows, table=False),
                 trained=trained, robust=robust,
                 others=others,
                 beyond=beyond_markdown(beyond_rows(runs_root)), open_trained=open_done,
                 beside=setting_figures.get(plan.answer_setting(), {}))
    if legacy_root is not None:
        wrote = L.write_into(out / "STATUS.md", L.legacy_markdown(L.legacy_table(load_metrics(legacy_root), metrics)))
        print(f"{'wrote' if wrote else 'skipped'} the legacy table of {out / 'STATUS.md'}"
              + ("" if wrote else f": no file with its marker lines ({L.BEGIN[:24]}...)"))
    print(f"wrote {out / 'table3.csv'}, {out / 'table4.csv'}, {out / 'README.md'}, {out / 'runs.md'}")
    if check:
        print("pipeline check: no claim verdicts at this scale")
    else:
        for num, title, verdict, _ in claims:
            print(f"claim ({num}) {title}: {verdict}")
    return {"table3": t3, "table4": t4, "figures": figures, "claims": claims, "contact": stats4, "progress": prog}


def _beside(traces: dict) -> str:
    """Fig. 5's caption tail where it has the panel of every seed's contact and flight means."""
    return (f", beside each seed's contact / flight means (seeds {', '.join(map(str, sorted(traces)))})"
            if len(traces) > 1 else "")


def _of_seeds(none: dict, abl: dict) -> str:
    """Fig. 6's caption tail: the training seeds it spans (those with both evaluations' traces)."""
    seeds = sorted(set(none) & set(abl))
    if len(seeds) > 1:
        return f" (training seeds {', '.join(map(str, seeds))}: mean over seeds, their min-max band)"
    return f" (training seed {seeds[0]})" if seeds else ""


def _setting_figures(runs_root: Path, out: Path, setting: str) -> dict:
    """Figures 3-6 of one setting's runs (its weights over training; the dash traces of its
    evaluations in its training engine) as fig<k>_..._<setting>.png; name -> (made, caption)."""
    weights = load_weights(runs_root, setting)
    tr = load_all_traces(runs_root, "dash", "flat", "proposed", "none", setting)
    none = tr[min(tr)] if tr else None
    seed = int(none.seed.iloc[0]) if none is not None else None
    abl = load_all_traces(runs_root, "dash", "flat", "proposed", "no_torque", setting)
    specs = [(f"fig3_w_pos_{setting}.png", lambda p: F.plot_w_pos(weights, p, f", {setting}"),
              f"w_pos over training, {setting}"),
             (f"fig4_w_tau_{setting}.png", lambda p: F.plot_w_tau(weights, p, f", {setting}"),
              f"w_tau over training, {setting}"),
             (f"fig5_dash_torque_weight_contacts_{setting}.png", lambda p: F.plot_torque_contacts(none, p, by_seed=tr),
              f"dash torque weight and foot contacts, {setting}, seed {seed}" + _beside(tr)),
             (f"fig6_no_torque_ablation_{setting}.png", lambda p: F.plot_no_torque(tr, abl, p),
              f"dash with vs without the torque path, {setting}" + _of_seeds(tr, abl))]
    made = {}
    for name, fn, caption in specs:
        ok = bool(fn(out / name))
        made[name] = (ok, caption if ok else "no runs or traces of this setting yet")
    return made


def parser() -> argparse.ArgumentParser:
    from . import __doc__ as doc

    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/paper"), help="directory of <task>_<terrain>_<controller>/")
    ap.add_argument("--out", type=Path, default=Path("results"), help="where the tables, figures, README go")
    ap.add_argument("--legacy", type=Path, default=None,
                    help="earlier runs (results/runs_legacy): their final action std in the std figure, their "
                         "returns in STATUS.md's legacy table")
    ap.add_argument("--scale", default="paper", choices=sorted(SEEDS),
                    help="the scale whose plan (experiments/plan.py) the progress section counts")
    return ap


def main(argv: list[str] | None = None) -> dict:
    a = parser().parse_args(argv)
    if not a.runs.is_dir():
        print(f"note: --runs {a.runs} does not exist; every run is 'not run'")
    return build(a.runs, a.out, a.legacy, a.scale)
