"""The plan make reproduce runs (experiments/plan.py) and the README's progress table over it."""

from __future__ import annotations

import json

import pytest

from experiments import plan, reproduce
import pandas as pd

from experiments.report.progress import progress, progress_markdown, time_left
from experiments.report.runs import load_metrics


def test_the_plan_is_every_table_cell_times_its_seeds_plus_the_two_seed_1_baselines():
    got = plan.trainings("paper")
    cells = {(t, tr, c) for t, tr, c, _ in got}
    assert cells == {("velocity", "flat", "proposed"), ("velocity", "flat", "hybrid"),
                     ("velocity", "uneven", "proposed"), ("velocity", "uneven", "hybrid"),
                     ("dash", "flat", "proposed"), ("dash", "flat", "hybrid"),
                     ("velocity", "flat", "joint_pd"), ("dash", "flat", "position_only")}
    assert len(got) == 6 * 3 + 2 and len(set(got)) == len(got)
    assert ("velocity", "flat", "joint_pd", 1) in got and ("velocity", "flat", "joint_pd", 2) not in got
    assert plan.mpc_evaluations("smoke") == [("velocity", "flat", "mpc", 12345), ("velocity", "flat", "mpc", 12346),
                                             ("velocity", "uneven", "mpc", 12345), ("velocity", "uneven", "mpc", 12346)]


def test_a_sweep_file_without_a_controller_axis_is_named_in_the_error(tmp_path, monkeypatch):
    (tmp_path / "bad.yaml").write_text("defaults:\n  - /task: dash\nhydra:\n  sweeper:\n    params:\n      terrain: flat\n")
    monkeypatch.setattr(plan, "EXPERIMENTS", tmp_path)
    with pytest.raises(ValueError, match=r"bad\.yaml: names no controller"):
        plan.sweep_cells("bad")


def test_reproduce_trains_and_evaluates_the_baselines_of_the_plan():
    # the PyBullet stages (each also runs again in MuJoCo: tests/experiments/test_sim_to_sim.py)
    argvs = [" ".join(st.argv) for st in reproduce.stages("smoke", reproduce.ROOT / "scratch", ("tables",))
             if "env.sim.engine=mujoco" not in st.argv]
    for task, terrain, controller in plan.BASELINES:
        for module in ("a1_softmix.train", "a1_softmix.evaluate"):
            assert sum(f"-m {module} +task={task} terrain={terrain} controller={controller}" in a
                       for a in argvs) == 1, (module, controller)


def _touch(path, text="x"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def _eval(run, tag, **m):
    _touch(run / "eval" / tag / "metrics.json", json.dumps({"mean_return": 0.0, "eval_seed": 12345, **m}))


def test_each_planned_training_is_counted_in_the_state_its_files_show(tmp_path):
    runs, stash = tmp_path / "runs", tmp_path / "results" / "in_progress"
    done = runs / "velocity_flat_proposed" / "seed1"
    _touch(done / "summary.json", "{}")
    _eval(done, "none", ablation="none", mean_return=56.5)
    _eval(done, "no_torque", ablation="no_torque", mean_return=46.25)
    _touch(runs / "velocity_flat_proposed" / "seed2" / "summary.json", "{}")      # trained, no eval yet
    for it in (0, 50, 100):                                                      # training here ...
        _touch(runs / "velocity_uneven_hybrid" / "seed2" / f"model_{it}.pt")
    _touch(stash / "dash_flat_hybrid" / "seed1" / "model_895.pt")               # ... or only in a stash
    _touch(runs / "dash_flat_hybrid" / "seed1" / "model_850.pt")                 # older than the stash
    mpc = runs / "velocity_flat_mpc" / "seed1"
    _eval(mpc, "none", ablation="none", mean_return=57.0)
    _eval(mpc, "none_seed12346", ablation="none", mean_return=58.0, eval_seed=12346)

    prog = progress(load_metrics(runs), runs, stash, "smoke").set_index(["task", "terrain", "controller", "seed"]).sort_index()
    assert len(prog) == len(plan.trainings("smoke")) + len(plan.mpc_evaluations("smoke"))
    r = prog.loc[("velocity", "flat", "proposed", 1)]
    assert (r.state, r.mean_return, r.no_torque_return) == ("evaluated", 56.5, 46.25)
    assert prog.loc[("velocity", "flat", "proposed", 2)].state == "trained"
    assert tuple(prog.loc[("velocity", "uneven", "hybrid", 2)][["state", "iteration"]]) == ("training", 100)
    assert tuple(prog.loc[("dash", "flat", "hybrid", 1)][["state", "iteration"]]) == ("training", 895)
    assert prog.loc[("dash", "flat", "position_only", 1)].state == "not started"
    assert list(prog.loc[("velocity", "flat", "mpc")].state) == ["evaluated", "evaluated"]
    assert list(prog.loc[("velocity", "uneven", "mpc")].state) == ["not started", "not started"]

    md = progress_markdown(prog.reset_index(), "smoke")
    n = len(plan.trainings("smoke"))
    assert (f"Of the {n} trainings of the `tables` setting at smoke scale (experiments/plan.py SETTINGS;"
            " `make reproduce` runs every setting, `SETTINGS=tables` this one): 1 trained and"
            " evaluated, 1 trained and not yet evaluated, 2 under way") in md
    assert f"{n - 4} not started" in md and "2 of 4 evaluation seeds" in md
    assert "| velocity / flat / proposed | 1 (56.50; no torque 46.25) | 2 | — | — |" in md
    assert "| dash / flat / hybrid | — | — | 1 (iteration 895) | 2 |" in md
    assert "| velocity / flat / mpc (eval seeds) | 12345 (57.00); 12346 (58.00) | — | — | — |" in md


def test_time_left_prices_each_missing_iteration_at_its_terrains_pace_and_halves_one_worker_runs():
    assert plan.iterations("smoke") == 4  # conf/scale/smoke.yaml
    summaries = pd.DataFrame([
        {"task": "velocity", "terrain": "flat", "iterations": 4, "wall_s_total": 3600.0,
         "speed": {"num_workers": 2}},                                      # 900 s/it of the machine
        {"task": "velocity", "terrain": "uneven", "iterations": 4, "wall_s_total": 4000.0,
         "speed": {"num_workers": 1}},                                      # beside another: 500 s/it
    ])
    row = lambda t, tr, c, seed, state, it=None: {"task": t, "terrain": tr, "controller": c, "seed": seed,
                                                  "seed_kind": "seed", "state": state, "iteration": it,
                                                  "mean_return": 1.0 if state == "evaluated" else None,
                                                  "no_torque_return": None}
    prog = pd.DataFrame([
        row("velocity", "flat", "proposed", 1, "evaluated"),
        row("velocity", "flat", "hybrid", 1, "trained"),
        row("velocity", "flat", "hybrid", 2, "training", 1),     # model_1.pt: 2 iterations left, 900 s each
        row("velocity", "uneven", "hybrid", 1, "not started"),   # 4 × 500
        row("dash", "flat", "proposed", 1, "not started"),       # no dash run finished: 4 × median(900, 500)
        {**row("velocity", "flat", "mpc", 12345, "not started"), "seed_kind": "eval seed"},
    ])
    n, hours = time_left(prog, summaries, "smoke")
    assert n == 10 and hours == pytest.approx((2 * 900 + 4 * 500 + 4 * 700) / 3600)
    assert time_left(prog, pd.DataFrame(), "smoke") == (10, None)
    md = progress_markdown(prog, "smoke", summaries)
    assert "Left to train: 10 iterations, about 1.8 h of the machine" in md
    assert "with the 1.6 h the finished trainings took" in md and "the tables' trainings at smoke scale take about 3 h of this machine." in md  # 1.0 + 0.56 h
    assert "Left to train: 10 iterations (no finished training to price them by)." in progress_markdown(
        prog, "smoke", pd.DataFrame())
    done = prog.assign(state="evaluated")
    assert "Left to train: nothing; the trainings took 1.6 h of this machine (summary.json)." in progress_markdown(
        done, "smoke", summaries)


def test_reproduce_at_paper_scale_runs_every_seed_ablation_and_mpc_eval_seed_each_cell_the_faster_way():
    argvs = [" ".join(st.argv) for st in reproduce.stages("paper", reproduce.ROOT / "results", ("tables",))
             if "env.sim.engine=mujoco" not in st.argv]
    side = " ".join(reproduce.SIDE_BY_SIDE)

    def one(*parts):
        hits = [a for a in argvs if all(p in a for p in parts)]
        assert len(hits) == 1, (parts, hits)
        return hits[0]

    flat = one("a1_softmix.train -m", "+experiment=table3", "terrain=flat", "seed=1,2,3", "scale=paper")
    assert side not in flat  # flat: alone on both cores is the faster way
    assert side in one("a1_softmix.train -m", "+experiment=table3", "terrain=uneven", "seed=1,2,3")
    assert side in one("a1_softmix.train -m", "+experiment=table4", "seed=1,2,3")
    one("a1_softmix.evaluate -m", "+experiment=table3", "seed=1,2,3")
    one("a1_softmix.evaluate -m", "+experiment=table4", "seed=1,2,3")
    one("a1_softmix.evaluate -m", "+experiment=mpc", "eval.seed=12345,12346,12347")
    one("a1_softmix.evaluate -m", "+experiment=ablation", "seed=1,2,3")
    one("a1_softmix.evaluate -m", "+task=dash", "ablation=no_torque", "seed=1,2,3")
    assert one("experiments.report").endswith("--scale paper" + (f" --legacy {reproduce.LEGACY}" if reproduce.LEGACY.is_dir() else ""))
    assert [a.split()[0] for a in argvs[-2:]] == ["collect", "gifs"]


def test_a_command_line_terrain_replaces_the_sweep_files_terrain_axis():
    """reproduce's flat and uneven Table III stages rely on Hydra's basic sweeper letting the
    command line win over hydra.sweeper.params."""
    from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
    from hydra.core.override_parser.overrides_parser import OverridesParser
    file_axes = [f"{k}={','.join(sorted({c[i] for c in plan.sweep_cells('table3')}))}"
                 for i, k in ((1, "terrain"), (2, "controller"))]
    jobs = BasicSweeper.split_arguments(OverridesParser.create().parse_overrides(
        [*file_axes, "terrain=flat", "seed=1,2"]), None)[0]
    assert sorted(tuple(sorted(j)) for j in jobs) == sorted(
        tuple(sorted([f"controller={c}", "terrain=flat", f"seed={s}"])) for c in ("hybrid", "proposed") for s in (1, 2))


def test_every_setting_says_what_is_left_at_the_pace_of_its_own_trainings_and_the_open_questions_count():
    summaries = pd.DataFrame([{"task": "dash", "terrain": "flat", "iterations": 4, "wall_s_total": 7200.0,
                               "speed": {"num_workers": 2}}])  # 1800 s/it of the machine
    row = lambda seed, state, it=None: {"setting": "motor_physics", "task": "dash", "terrain": "flat",  # noqa: E731
                                        "controller": "proposed", "seed": seed, "seed_kind": "seed", "state": state,
                                        "iteration": it, "mean_return": 1.0 if state == "evaluated" else None,
                                        "no_torque_return": None}
    prog = pd.DataFrame([row(1, "evaluated"), row(2, "training", 1), row(3, "not started")])
    md = progress_markdown(prog, "smoke", pd.DataFrame(), {"motor_physics": summaries}, (2, 33))
    assert "Left to train: 6 iterations, about 3.0 h of the machine at the pace of its finished trainings." in md
    assert "under `motor_physics`, experiments/plan.py VARIANTS): 2 of 33 trainings finished." in md
