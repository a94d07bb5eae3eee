"""The open questions (issue 41): the plan's arms, the pipeline's stages for them, and the page's
tables and answers on hand-made run files."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from experiments import plan, reproduce
from experiments.report import open_questions as Q


def _eval(run: Path, seed: int, tag: str, ret: float) -> None:
    d = run / f"seed{seed}" / "eval" / tag
    d.mkdir(parents=True)
    d.joinpath("metrics.json").write_text(json.dumps({"mean_return": ret, "fall_rate": 0.0, "real_speed_m_s": 1.0,
                                                      "sanity_violations": []}))


def test_the_plan_has_the_issues_thirty_three_trainings_each_in_a_folder_of_its_own():
    runs = plan.open_trainings("paper")
    assert len(runs) == 33
    names = {v.run_name(*c) for v, c, _ in runs}
    assert len(names) == 11  # 2 granularities x 2 cells, 4 controllers x 2 cells, 4 sizes, 1 depth
    assert "dash_flat_proposed_mujoco_a1_dc_motor_heads256x128-p64-t64x64" in names
    assert "velocity_uneven_proposed_foot_force_mujoco_a1_dc_motor_mlp512x256x128" in names
    assert not names & {plan.SETTINGS["motor_physics"].run_name(*c) for c in plan.REFERENCES["granularity"]}


def test_reproduce_trains_each_arm_two_at_a_time_and_evaluates_it_in_both_engines():
    stages = reproduce.stages("paper", Path("x"), ("open_questions",))
    trains = [s for s in stages if "a1_softmix.train" in s.argv]
    assert sum(1 for s in trains) == sum(len({c[:2] for c in v.cells}) for v in plan.VARIANTS)
    assert all("actuator=a1_dc_motor" in s.argv and "env.sim.engine=mujoco" in s.argv for s in trains)
    heads = [s for s in stages if "+actor=group_heads" in s.argv]
    assert len(heads) == 3  # its training, then its evaluation in MuJoCo and in PyBullet
    assert {a for s in heads[1:] for a in s.argv if a.startswith("env.sim.engine=")} == {
        "env.sim.engine=mujoco", "env.sim.engine=pybullet"}


def test_an_arm_against_its_reference_is_better_worse_or_unclear_by_the_welch_interval(tmp_path):
    ref = tmp_path / plan.SETTINGS["motor_physics"].run_name(*plan.DASH, "proposed")
    heads = next(v for v in plan.VARIANTS if v.question == "depth")
    arm = tmp_path / heads.run_name(*plan.DASH, "proposed")
    for s, (a, b) in enumerate(((200.0, 230.0), (201.0, 231.0), (199.0, 229.0)), 1):
        _eval(ref, s, "none", a)
        _eval(arm, s, "none", b)   # +30 in MuJoCo, every seed: an interval far above 0
        _eval(arm, s, "none_pybullet", b - 100)
    rows = Q.arm_rows(tmp_path, "depth")
    got = {(r["arm"][:9], r["engine"]): r for r in rows}
    assert got[("a head pe", "mujoco")]["returns"] == [230.0, 231.0, 229.0]
    assert got[("a head pe", "pybullet")]["returns"] == [130.0, 131.0, 129.0]
    text = Q.answer(rows)
    assert text.startswith("a head per controller group, the torque head one layer deeper on dash/flat/proposed: better (+30.00")
    _eval(ref, 4, "none", 100.0)  # the setting's seeds 4-5: not the arms' seeds 1-3, left out
    assert Q.answer(Q.arm_rows(tmp_path, "depth")) == text
    (arm / "seed3" / "eval" / "none" / "metrics.json").unlink()
    (arm / "seed3" / "eval" / "none").rmdir()
    _eval(arm, 3, "none", 150.0)  # a bad seed: the interval now straddles 0
    assert "unclear at 3 seeds" in Q.answer(Q.arm_rows(tmp_path, "depth"))


def test_each_width_is_compared_with_the_paper_width_of_its_own_number_of_controllers(tmp_path):
    """Half and double width of the four-controller mix against the four-controller mix at the
    paper's width, not against the three controllers: otherwise width and controllers mix."""
    st = plan.SETTINGS["motor_physics"]
    four = next(v for v in plan.VARIANTS if v.question == "fourth_controller")
    double4 = next(v for v in plan.VARIANTS if v.question == "size" and "double" in v.label and "four" in v.label)
    double3 = next(v for v in plan.VARIANTS if v.question == "size" and "double" in v.label and "three" in v.label)
    for s in (1, 2, 3):
        _eval(tmp_path / st.run_name(*plan.UNEVEN, "proposed"), s, "none", 50.0 + s)
        _eval(tmp_path / four.run_name(*plan.UNEVEN, "proposed_foot_force"), s, "none", 30.0 + s)
        _eval(tmp_path / double4.run_name(*plan.UNEVEN, "proposed_foot_force"), s, "none", 30.5 + s)
        _eval(tmp_path / double3.run_name(*plan.UNEVEN, "proposed"), s, "none", 50.5 + s)
    text = Q.answer(Q.arm_rows(tmp_path, "size"))
    assert f"{double4.label} on velocity/uneven/proposed_foot_force: unclear at 3 seeds (+0.50" in text, text
    assert f"{double3.label} on velocity/uneven/proposed: unclear at 3 seeds (+0.50" in text, text
    assert "reference (the paper's widths, four controllers) on" not in text


def test_iterations_to_ninety_percent_of_the_final_return_by_hand():
    r = [0.0] * 50 + [9.0] * 10 + [10.0] * 140  # final (last 100) 10.0: 90% is 9.0, first at iteration 50
    assert Q.iterations_to_90(pd.DataFrame({"iteration": range(200), "mean_reward": r})) == 50
    assert Q.iterations_to_90(pd.DataFrame({"iteration": range(10), "mean_reward": [1.0] * 10})) is None


def test_the_page_names_every_question_and_its_sentence(tmp_path):
    text = Q.write_open_questions(tmp_path, tmp_path, "python -m experiments.report")
    for q, sentence in plan.QUESTIONS.items():
        assert f"## {Q.TITLES[q]}" in text and sentence in text
    assert text.count("**Answer.**") == 4 and "PPO iterations to 90% of the final training reward" in text
