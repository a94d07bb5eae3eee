"""The verdict per evidence set and the robust verdict (experiments/report/evidence.py), on
hand-made run files: the same claims.py rules on each setting's evaluations in each engine."""

from __future__ import annotations

import json
from pathlib import Path

from experiments import plan
from experiments.report import evidence as E
from experiments.report.runs import engine_view, load_metrics


def _eval(root: Path, run: str, seed: int, tag: str, ret: float, **kw) -> None:
    d = root / run / f"seed{seed}" / "eval" / tag
    d.mkdir(parents=True)
    m = {"mean_return": ret, "fall_rate": 0.0, "vx_rmse": 0.1, "mean_vx": 1.0, "mean_air_time": 0.1,
         "num_episodes": 64, "episode_s": 20.0, "ablation": tag.split("_")[0], "eval_seed": 12345, "commit": "abc",
         **kw}
    (d / "metrics.json").write_text(json.dumps(m))


def _dash(root: Path, proposed_mj, hybrid_mj, proposed_pb, hybrid_pb) -> None:
    """The motor_physics dash cells, one value per seed in each engine (trained on MuJoCo: its
    own evaluation is eval/none, PyBullet's eval/none_pybullet)."""
    st = plan.SETTINGS["motor_physics"]
    for ctrl, mj, pb in (("proposed", proposed_mj, proposed_pb), ("hybrid", hybrid_mj, hybrid_pb)):
        for seed, (a, b) in enumerate(zip(mj, pb), 1):
            _eval(root, st.run_name("dash", "flat", ctrl), seed, "none", a)
            _eval(root, st.run_name("dash", "flat", ctrl), seed, "none_pybullet", b)


def test_engine_view_refuses_an_evaluation_whose_metrics_name_another_engine_than_its_folder(tmp_path):
    import pytest

    run = plan.SETTINGS["motor_physics"].run_name("dash", "flat", "proposed")
    _eval(tmp_path, run, 1, "none", 200.0, engine="mujoco")
    _eval(tmp_path, run, 1, "none_pybullet", 190.0, engine="mujoco")  # a MuJoCo result filed as PyBullet's
    with pytest.raises(ValueError, match=r"none_pybullet: metrics.json records engine 'mujoco'.*'pybullet'"):
        engine_view(load_metrics(tmp_path, "motor_physics"), "mujoco")


def test_the_evidence_sets_are_the_tables_in_pybullet_then_motor_physics_in_mujoco_and_pybullet():
    got = [(ev.key, ev.setting, ev.engine) for ev in E.evidence_sets()]
    assert got == [("a", "tables", "pybullet"), ("b", "motor_physics", "mujoco"), ("c", "motor_physics", "pybullet")]


def test_engine_view_reads_each_engines_evaluations_of_a_settings_runs_as_the_protocol(tmp_path):
    _dash(tmp_path, [200.0], [150.0], [120.0], [130.0])
    mpc = plan.SETTINGS["motor_physics"].mpc_run_name("velocity", "flat")  # under the tables' engine
    _eval(tmp_path, mpc, 1, "none_mujoco_seed12346", 55.0, eval_seed=12346)
    _eval(tmp_path, mpc, 1, "none", 54.0)
    m = load_metrics(tmp_path, "motor_physics")
    mj, pb = engine_view(m, "mujoco"), engine_view(m, "pybullet")
    assert sorted(zip(mj.controller, mj.protocol, mj.mean_return)) == [
        ("hybrid", "none", 150.0), ("mpc", "none", 55.0), ("proposed", "none", 200.0)]
    assert sorted(zip(pb.controller, pb.protocol, pb.mean_return)) == [
        ("hybrid", "none", 130.0), ("mpc", "none", 54.0), ("proposed", "none", 120.0)]
    assert load_metrics(tmp_path).empty  # none of these is a run of the tables


def test_engines_that_agree_give_the_robust_verdict_and_engines_that_differ_say_which_says_what(tmp_path):
    # dash, five seeds: MuJoCo proposed 200 +- 1 over hybrid 150 +- 1 (far beyond any interval);
    # PyBullet proposed 100 over hybrid 150: the paper's side in one engine, the other side in the other
    _dash(tmp_path, [199, 200, 201, 200, 200], [149, 150, 151, 150, 150], [99, 100, 101, 100, 100],
          [149, 150, 151, 150, 150])
    by = {ev: E.claims_of(tmp_path, ev) for ev in E.evidence_sets()}
    b, c = (by[ev][1][2] for ev in E.evidence_sets()[1:])
    assert b.startswith("supported") and c.startswith("not supported")
    rows = E.answer(by)
    # only the dash is run: MuJoCo's support is only where measured, and the page says so
    assert rows[1][2] == "depends on the engine (MuJoCo: supported (only where measured); PyBullet: not supported)"
    assert rows[0][2] == "not measured" and rows[0][3] == "n/a"  # no MPC, no velocity cell
    _dash(tmp_path / "same", [199, 200, 201, 200, 200], [149, 150, 151, 150, 150], [199, 200, 201, 200, 200],
          [149, 150, 151, 150, 150])
    rows = E.answer({ev: E.claims_of(tmp_path / "same", ev) for ev in E.evidence_sets()})
    assert rows[1][2] == "supported (only where measured)" and rows[1][3] == "n/a"  # the tables have no run here
    md = E.evidence_markdown(by, E.answer(by))
    assert "| 2 | proposed beats hybrid (velocity flat, uneven, dash) |" in md and "(b) motor_physics in MuJoCo" in md
    claim3 = next(ln for ln in md.splitlines() if ln.startswith("| 3 |"))
    assert "from training: one verdict, not two engines" in claim3  # weights.csv: the same in both engines
    assert "from training" not in next(ln for ln in md.splitlines() if ln.startswith("| 2 |"))
    sentence = E.robust_sentence(E.answer(by), "1 of 36 planned trainings evaluated")
    assert "find one engine-dependent (claim 2: supported in MuJoCo, not supported in PyBullet)" in sentence
    assert "unclear (claim 2)" not in sentence and sentence.endswith(", with 1 of 36 planned trainings evaluated.")


def test_robust_keeps_only_where_measured_when_an_engine_lacks_cells():
    assert E.robust({"MuJoCo": "supported (only where measured)", "PyBullet": "supported"}) == \
        "supported (only where measured)"
    assert E.robust({"MuJoCo": "supported", "PyBullet": "supported"}) == "supported"


def test_claims_md_lists_a_robust_contradiction_among_the_disagreements(tmp_path):
    import pandas as pd

    from experiments.report.readme import write_claims_md

    rows = [(2, "b", "unclear", "same"), (3, "c", "not supported", "differs (unclear)"),
            (4, "d", "depends on the engine (MuJoCo: supported; PyBullet: unclear)", "n/a")]
    partly = "unclear (the means partly agree with the paper (2 of 3 comparisons))"
    mujoco = E.evidence_sets()[1]
    others = {mujoco: [(2, "b", partly, "the comparisons"), (3, "c", "not supported", "w_tau"), (4, "d", partly, "x")]}
    text = write_claims_md(tmp_path, "cmd", [], pd.DataFrame(), pd.DataFrame(), others=others, robust_rows=rows,
                           robust_label="motor_physics")
    dis = text.split("## Where ours disagrees with the paper")[1]
    assert 'claim (3) "c" under motor_physics: not supported (the robust verdict)' in dis
    assert 'claim (4) "d" under motor_physics: depends on the engine' in dis
    # an unclear robust verdict whose means partly go the other way in one engine is listed with that engine
    assert f'claim (2) "b" in {mujoco.label}: {partly}' in dis
    assert 'claim (4) "d" in' not in dis and 'claim (3) "c" in' not in dis  # listed once, by its robust verdict
    assert "if any one of its comparisons is" in text  # the combining rule is published


def test_robust_needs_every_engine():
    assert E.robust({"MuJoCo": "supported", "PyBullet": "not measured"}) == "not measured"
    assert E.robust({"MuJoCo": "unclear (one seed)", "PyBullet": "unclear (an interval straddles)"}) == "unclear"


def test_beyond_the_paper_sets_the_other_floor_beside_the_answer_settings_cells_in_each_engine(tmp_path):
    from experiments.report.beyond import beyond_markdown, beyond_rows

    _dash(tmp_path, [240.0, 250.0], [230.0, 250.0], [190.0, 200.0], [200.0, 200.0])  # mu 5 (the paper's)
    mu = plan.SETTINGS["motor_physics_mu0.8"]
    for ctrl, ret in (("proposed", 150.0), ("hybrid", 100.0)):
        _eval(tmp_path, mu.run_name("dash", "flat", ctrl), 1, "none", ret, real_speed_m_s=3.9,
              joint_speed_unclamped_p99_rad_s=25.0)
    rows = {(r["setting"], r["engine"], r["cell"]): r for r in beyond_rows(tmp_path)}
    base = rows[("motor_physics", "mujoco", "dash/flat/proposed")]
    assert base["mean_return"] == 245.0 and base["seeds"] == [1, 2] and base["ratio"] == 245.0 / 240.0
    low = rows[("motor_physics_mu0.8", "mujoco", "dash/flat/proposed")]
    assert low["ratio"] == 1.5 and low["joint_p99"] == 25.0 and low["half"] is None  # one seed: no interval
    assert ("motor_physics_mu0.8", "pybullet", "dash/flat/proposed") not in rows  # not evaluated there yet
    md = beyond_markdown(list(rows.values()))
    # † : 25 rad/s is past the A1's 21 (sanity.BOUNDS)
    assert "| `motor_physics_mu0.8` | MuJoCo | dash/flat/proposed | 150.00† | 0.00 | 3.90 | 25.0 | 1 | 1.50 |" in md
