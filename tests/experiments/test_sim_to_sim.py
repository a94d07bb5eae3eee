"""The sim-to-sim report (experiments/report/sim_to_sim.py) and reproduce's MuJoCo stages, on
hand-made evaluations: a MuJoCo evaluation is its own protocol, never averaged into
PyBullet's, and the table sets the two engines side by side over the seeds both ran."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from experiments import reproduce
from experiments.report import load_metrics
from experiments.report import sim_to_sim as S


def _eval(root: Path, run: str, seed: int, tag: str, **kw) -> None:
    d = root / run / f"seed{seed}" / "eval" / tag
    d.mkdir(parents=True)
    m = {"mean_return": 50.0, "fall_rate": 0.0, "real_speed_m_s": 1.0, "joint_speed_p99_rad_s": 21.0,
         "joint_speed_unclamped_p99_rad_s": 21.0, "ablation": "none", "command": None, "eval_seed": 12345,
         "commit": "abc", "sanity_violations": []}
    m.update(kw)
    (d / "metrics.json").write_text(json.dumps(m))


def test_a_mujoco_evaluation_is_its_own_protocol_and_the_table_pairs_the_seeds_both_engines_ran(tmp_path):
    run = "velocity_flat_proposed"
    _eval(tmp_path, run, 1, "none", mean_return=50.0, fall_rate=0.0)
    _eval(tmp_path, run, 2, "none", mean_return=60.0, fall_rate=0.1)
    _eval(tmp_path, run, 1, "none_mujoco", mean_return=40.0, fall_rate=0.2, joint_speed_unclamped_p99_rad_s=30.0)
    _eval(tmp_path, run, 1, "none_n4_ep2s", mean_return=1.0)  # a user's quick check: another protocol
    m = load_metrics(tmp_path)
    assert sorted(m.protocol) == ["none", "none", "none_mujoco", "none_n4_ep2s"]
    rows = S.sim_to_sim_rows(m)
    assert len(rows) == 1
    r = rows[0]
    # seed 1 only: the one evaluated in both engines
    assert (r["seeds"], r["mean_return_pybullet"], r["mean_return_mujoco"]) == ([1], 50.0, 40.0)
    assert r["return_ratio"] == pytest.approx(0.8)
    assert (r["fall_rate_pybullet"], r["fall_rate_mujoco"]) == (0.0, 0.2)
    assert (r["joint_pybullet"], r["joint_mujoco"]) == (21.0, 30.0)
    md = S.sim_to_sim_markdown(m)
    assert "| velocity/flat/proposed | 1 seed | 50.00 → 40.00 |" in md and "| 0.80 |" in md


def test_the_mpcs_eval_seeds_are_its_seeds_in_both_engines(tmp_path):
    for tag, seed, ret in (("none", 12345, 57.0), ("none_seed12346", 12346, 58.0),
                           ("none_mujoco", 12345, 55.0), ("none_mujoco_seed12346", 12346, 53.0)):
        _eval(tmp_path, "velocity_flat_mpc", 1, tag, eval_seed=seed, mean_return=ret)
    r = S.sim_to_sim_rows(load_metrics(tmp_path))[0]
    assert (r["seeds"], r["mean_return_pybullet"], r["mean_return_mujoco"]) == ([12345, 12346], 57.5, 54.0)


def test_no_mujoco_evaluation_no_table():
    import pandas as pd

    assert S.sim_to_sim_markdown(pd.DataFrame()) == "" and S.claims_engines_markdown([], pd.DataFrame()) == ""


def test_reproduce_evaluates_everything_again_in_mujoco_after_pybullet():
    stages = reproduce.stages("paper", Path("results"), ("tables",))
    pybullet = [s for s in stages if "a1_softmix.evaluate" in s.argv and "env.sim.engine=mujoco" not in s.argv]
    mujoco = [s for s in stages if "a1_softmix.evaluate" in s.argv and "env.sim.engine=mujoco" in s.argv]
    assert len(mujoco) == len(pybullet) > 0
    # the same evaluations, of the PyBullet-trained runs, even where a MuJoCo-trained one exists
    assert [s.argv[:-2] for s in mujoco] == [s.argv for s in pybullet]
    assert all(s.argv[-2:] == ["env.sim.engine=mujoco", "eval.trained_engine=pybullet"] for s in mujoco)
    assert stages.index(mujoco[0]) > stages.index(pybullet[-1])


def test_a_run_trained_on_other_physics_stays_out_of_the_tables():
    from experiments.report.runs import parse_run_name

    assert parse_run_name("dash_flat_proposed_mujoco_a1_dc_motor") is None
    assert parse_run_name("velocity_flat_hybrid_urdf") is None
    assert parse_run_name("velocity_flat_position_only") == ("velocity", "flat", "position_only")


def test_the_motor_physics_table_sets_each_new_cell_beside_the_tables_one(tmp_path):
    from experiments.report import motor_physics as M

    _eval(tmp_path, "dash_flat_proposed", 1, "none", mean_return=200.0, real_speed_m_s=5.9,
          sanity_violations=["real_speed_m_s"])
    _eval(tmp_path, "dash_flat_hybrid", 1, "none", mean_return=100.0)
    new = "dash_flat_proposed_mujoco_a1_dc_motor"
    _eval(tmp_path, new, 1, "none", mean_return=150.0, real_speed_m_s=3.5, joint_speed_unclamped_p99_rad_s=22.0)
    _eval(tmp_path, new, 1, "none_pybullet", mean_return=120.0, real_speed_m_s=3.0)
    (tmp_path / new / "seed1" / "summary.json").write_text("{}")
    stash = tmp_path / "in_progress" / "dash_flat_hybrid_mujoco_a1_dc_motor" / "seed1"
    stash.mkdir(parents=True)
    (stash / "model_650.pt").write_bytes(b"")
    rows = {(r["cell"], r["where"]): r for r in M.motor_physics_rows(tmp_path, tmp_path / "in_progress")}
    assert rows[("dash/flat/proposed", "MuJoCo, a1_dc_motor")]["real_speed_m_s"] == 3.5
    assert rows[("dash/flat/proposed", "PyBullet, a1_dc_motor")]["mean_return"] == 120.0
    assert rows[("dash/flat/proposed", "tables: PyBullet, a1_motor")]["sanity"] == "real_speed_m_s"
    assert rows[("dash/flat/hybrid", "MuJoCo, a1_dc_motor")]["state"] == "training (iteration 650)"
    assert M.dash_ratio(list(rows.values()), "tables: PyBullet, a1_motor") == 2.0
    assert M.dash_ratio(list(rows.values()), "MuJoCo, a1_dc_motor") is None  # the hybrid is still training


def test_reproduce_runs_each_setting_from_the_one_list_trained_on_its_engine_evaluated_in_each():
    from experiments import plan

    st = plan.SETTINGS["motor_physics"]
    stages = reproduce.stages("paper", Path("x"), ("motor_physics",))
    argvs = [" ".join(s.argv) for s in stages]
    trains = [a for a in argvs if "a1_softmix.train" in a]
    # every training of the setting, on its physics, two at a time, five seeds a table cell
    assert trains and all(set(st.overrides) <= set(a.split()) and " ".join(reproduce.SIDE_BY_SIDE) in a
                          for a in trains)
    runs = {(t, tr, c, s) for a in trains for t, tr, cs, ss in [_axes(a)] for c in cs for s in ss}
    assert runs == set(plan.trainings("paper", "motor_physics")) and len(runs) == 6 * 5 + 2 * 3
    evals = [a for a in argvs if "a1_softmix.evaluate" in a]
    for engine in ("mujoco", "pybullet"):  # every policy in both engines, the run trained on MuJoCo
        mine = [a for a in evals if f"env.sim.engine={engine}" in a.split()]
        assert all("actuator=a1_dc_motor" in a.split() for a in mine)
        policies = {(t, tr, c, s) for a in mine if "ablation=" not in a and "+experiment=mpc" not in a
                    for t, tr, cs, ss in [_axes(a)] for c in cs for s in ss}
        assert policies == runs and all("eval.trained_engine=mujoco" in a for a in mine if "mpc" not in a)
        ablated = {(t, tr, s) for a in mine if "ablation=no_torque" in a for t, tr, cs, ss in [_axes(a)] for s in ss}
        assert ablated == {(t, tr, s) for t, tr, c, s in runs if c == "proposed"}
        assert sum("+experiment=mpc eval.seed=12345,12346,12347" in a for a in mine) == 1
    assert not [a for a in argvs if "+experiment=table3" in a and "a1_softmix.train" in a]  # no tables stage
    mu = reproduce.stages("paper", Path("x"), ("motor_physics_mu0.8",))
    assert all("terrain.friction=1.6" in s.argv for s in mu if s.argv[1].startswith("a1_softmix"))
    assert not [s for s in mu if "+experiment=mpc" in s.argv]


def _axes(argv: str):
    """(task, terrain, controllers, seeds) of one setting stage's command line."""
    d = dict(x.lstrip("+").split("=", 1) for x in argv.split() if "=" in x)
    return d["task"], d["terrain"], d["controller"].split(","), [int(s) for s in d["seed"].split(",")]


def test_reproduce_names_a_setting_that_does_not_exist_in_one_line(capsys):
    assert reproduce.main(["scale=smoke", "settings=motor,tables"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "settings=motor,tables: 'motor' is no setting; allowed: tables, motor_physics" in err[0]


def test_the_gif_stage_renders_the_tables_runs_and_leaves_the_motor_physics_runs_out(tmp_path, monkeypatch):
    calls = []
    monkeypatch.setattr(reproduce.subprocess, "run", lambda argv, **kw: calls.append(argv))
    for name in ("dash_flat_proposed", "dash_flat_proposed_mujoco_a1_dc_motor"):
        (tmp_path / name / "seed1").mkdir(parents=True)
        (tmp_path / name / "seed1" / "policy.pt").write_bytes(b"")
    reproduce.render_all(tmp_path, tmp_path / "gifs", 0.4)
    assert [c[c.index("--controller") + 1] for c in calls] == ["proposed"]


@pytest.mark.parametrize("speed, left", [(3.5, False), (5.5, True)])
def test_what_the_motor_physics_changed_names_speed_joint_ratio_sanity_and_what_is_left_past_the_bound(
        tmp_path, speed, left):
    from experiments.report import motor_physics as M

    _eval(tmp_path, "dash_flat_proposed", 1, "none", mean_return=200.0, real_speed_m_s=5.9, mean_w_torque=0.38)
    _eval(tmp_path, "dash_flat_hybrid", 1, "none", mean_return=100.0, real_speed_m_s=5.7)
    for name, ret in (("dash_flat_proposed_mujoco_a1_dc_motor", 150.0), ("dash_flat_hybrid_mujoco_a1_dc_motor", 100.0)):
        _eval(tmp_path, name, 1, "none", mean_return=ret, real_speed_m_s=speed, joint_speed_unclamped_p99_rad_s=26.7,
              motor_work_off_curve_share=0.006, mean_w_torque=0.44)
        _eval(tmp_path, name, 1, "none_pybullet", mean_return=ret / 2, real_speed_m_s=speed - 1.3)
    text = M.changes_markdown(M.motor_physics_rows(tmp_path))
    assert f"runs {speed:.2f} / {speed - 1.3:.2f} m/s" in text
    assert "26.7 / 21.0 rad/s p99" in text and "0.006 / n/a" in text
    assert "w_tau: 0.38 → 0.44 / n/a" in text
    assert "ratio: 2.00 → 1.50 / 1.50" in text  # proposed / hybrid: 200/100, then 150/100 and 75/50
    assert ("joint_speed_unclamped_p99_rad_s" in text) and (("real_speed_m_s" in text.split("sanity")[1]) == left)
    assert ("What is left" in text) == left
    if left:
        assert "differs by 1.3-1.3 m/s between the engines" in text


def test_a_motor_physics_runs_training_command_names_its_physics_even_from_an_older_summary():
    from a1_softmix.config import other_physics
    from experiments.report.commands import training_command

    setup = {"env.sim.engine": "mujoco", "actuator": "a1_dc_motor"}
    old = {"command": "python -m a1_softmix.train +task=dash terrain=flat controller=proposed scale=paper seed=1",
           "setup": setup}
    want = old["command"] + " env.sim.engine=mujoco actuator=a1_dc_motor"
    assert training_command(old) == want
    assert training_command({"command": want, "setup": setup}) == want  # written once, not twice
    assert other_physics("pybullet", "a1_motor") == {}
    assert other_physics("pybullet", "a1_dc_motor") == {"actuator": "a1_dc_motor"}
    # a run on another floor: its command names the friction, so it reproduces the run
    ground = {"command": old["command"], "setup": {**setup, "terrain.friction": 1.6}}
    assert training_command(ground) == want + " terrain.friction=1.6"


def test_a_cell_trained_on_mujoco_is_set_beside_its_pybullet_evaluation_and_the_cell_trained_on_pybullet(tmp_path):
    _eval(tmp_path, "velocity_flat_proposed", 1, "none", mean_return=58.0)  # the tables' cell, 2 seeds
    _eval(tmp_path, "velocity_flat_proposed", 2, "none", mean_return=56.0)
    run = "velocity_flat_proposed_mujoco"
    _eval(tmp_path, run, 1, "none", mean_return=57.0, fall_rate=0.0, commit="1111111aaaa")
    _eval(tmp_path, run, 1, "none_pybullet", mean_return=51.3, fall_rate=0.25, commit="1111111aaaa",
          sanity_violations=["motor_work_off_curve_share"])
    (tmp_path / run / "seed1" / "summary.json").write_text(json.dumps({"commits_all_sessions": ["2222222bbbb"]}))
    _eval(tmp_path, run, 2, "none", mean_return=99.0)  # seed 2 not yet evaluated in PyBullet: left out
    _eval(tmp_path, "dash_flat_proposed_mujoco_a1_dc_motor", 1, "none")  # other physics: not this table
    _eval(tmp_path, "dash_flat_proposed_mujoco_a1_dc_motor", 1, "none_pybullet")
    m = load_metrics(tmp_path)
    rows = S.trained_in_mujoco_rows(tmp_path, m)
    assert len(rows) == 1
    r = rows[0]
    assert (r["task"], r["terrain"], r["controller"], r["seeds"]) == ("velocity", "flat", "proposed", [1])
    assert (r["mean_return_mujoco"], r["mean_return_pybullet"]) == (57.0, 51.3)
    assert r["return_ratio"] == pytest.approx(0.9)
    assert (r["tables_return"], r["tables_seeds"]) == (57.0, 2)
    assert (r["train_commits"], r["commits"]) == (["2222222"], ["1111111"])
    md = S.trained_in_mujoco_markdown(rows)
    assert "| velocity/flat/proposed | 1 seed | 57.00 → 51.30 | 0.00 → 0.25 |" in md
    assert (r["sanity_mujoco"], r["sanity_pybullet"]) == ([], ["motor_work_off_curve_share"])
    assert "| 0.90 | 57.00 (2 seeds) | none → motor_work_off_curve_share | 2222222 | 1111111 |" in md
    assert S.trained_in_mujoco_markdown([]) == ""
