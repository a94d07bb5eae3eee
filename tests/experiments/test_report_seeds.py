"""experiments.report over seeds: intervals, interval verdicts, physics sanity marks, loading.

Numbers are computed by hand in the comments."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd
import pytest

from experiments import report as R
from experiments.report import claims as C
from experiments.report import stats as S
from experiments.report import tables as T


def _metrics(**kw) -> dict:
    base = {"mean_return": 0.0, "fall_rate": 0.0, "vx_rmse": 0.5, "mean_vx": 0.5, "mean_air_time": 0.1,
            "num_episodes": 2, "episode_s": 20.0, "ablation": "none", "checkpoint": None, "eval_seed": 12345,
            "command": None, "commit": "abc"}
    base.update(kw)
    return base


def _eval(root: Path, run: str, seed: int, tag: str, **kw) -> None:
    d = root / run / f"seed{seed}" / "eval" / tag
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps(_metrics(**kw)))


def _sane(speed: float = 1.0, **kw) -> dict:
    """The sanity figures of a new metrics.json (a1_softmix.sanity.summarize), all inside the bounds."""
    return {"real_speed_m_s": speed, "joint_speed_p99_rad_s": 10.0, "penetration_p99_m": 0.005,
            "energy_excess_max_j": 0.1, "sanity_violations": [], **kw}


# --------------------------------------------------------------------------- intervals
def test_t_interval_of_three_seeds_matches_the_hand_computed_one():
    # 50, 52, 57: mean 53, s = sqrt((9 + 1 + 16) / 2) = 3.606, t_{0.975,2} = 4.303, 4.303 * 3.606 / sqrt(3) = 8.96
    iv = S.t_interval([50.0, 52.0, 57.0])
    assert iv.n == 3 and iv.mean == pytest.approx(53.0)
    assert iv.half == pytest.approx(8.96, abs=0.005)
    assert (iv.lo, iv.hi) == pytest.approx((44.04, 61.96), abs=0.005)


def test_one_seed_has_a_value_and_no_interval():
    iv = S.t_interval([55.4])
    assert iv.mean == 55.4 and not iv.has_interval
    assert R.fmt(iv.mean, 2) == "55.40"
    from experiments.report.text import fmt_ci
    assert fmt_ci(iv.mean, iv.half, 2) == "55.40" and fmt_ci(53.0, 8.9567, 2) == "53.00 ± 8.96"


def test_welch_interval_of_two_seed_groups_matches_the_hand_computed_one():
    # a = 50, 52, 57 (mean 53, var 13); b = 40, 41, 45 (mean 42, var 7): se = sqrt(13/3 + 7/3) = 2.582,
    # df = (20/3)^2 / ((13/3)^2/2 + (7/3)^2/2) = 3.670, t_{0.975,3.67} = 2.878: 11 ± 7.43
    iv = S.welch_interval([50, 52, 57], [40, 41, 45])
    assert iv.mean == pytest.approx(11.0) and iv.df == pytest.approx(3.670, abs=1e-3)
    assert iv.half == pytest.approx(7.43, abs=0.005)


def test_paired_interval_uses_only_the_seeds_both_sides_have():
    # differences over seeds 1, 2, 3: 1, 2, 3 -> mean 2, s 1, t_{0.975,2} 4.303 / sqrt(3) = 2.484; seed 4 has no pair
    iv = S.paired_interval({1: 11.0, 2: 12.0, 3: 13.0, 4: 99.0}, {1: 10.0, 2: 10.0, 3: 10.0})
    assert iv.n == 3 and iv.mean == pytest.approx(2.0) and iv.half == pytest.approx(2.484, abs=1e-3)


# --------------------------------------------------------------------------- verdicts
@pytest.mark.parametrize("hybrid, expected", [
    ((40.0, 41.0, 45.0), "supported (only where measured)"),   # diff 11 ± 7.43: [3.57, 18.43] > 0
    ((60.0, 61.0, 65.0), "not supported"),                     # diff -11 ± 7.43: entirely below 0
    ((49.0, 55.0, 58.0),                                        # diff -1, var 13 vs 21: straddles 0
     "unclear (only where measured; an interval straddles no effect; the means go against the paper)"),
])
def test_proposed_beats_hybrid_verdict_follows_the_welch_interval(tmp_path, hybrid, expected):
    root = tmp_path / "runs"
    for seed, (p, h) in enumerate(zip((50.0, 52.0, 57.0), hybrid), start=1):
        _eval(root, "velocity_flat_proposed", seed, "none", mean_return=p)
        _eval(root, "velocity_flat_hybrid", seed, "none", mean_return=h)
    verdict, text = R.claim_proposed_beats_hybrid(R.load_metrics(root))
    assert verdict == expected
    assert "53.00 ± 8.96" in text and "Welch interval" in text


def test_one_seed_a_side_is_unclear_and_says_which_way_the_means_point(tmp_path):
    root = tmp_path / "runs"
    _eval(root, "velocity_flat_proposed", 1, "none", mean_return=50.0)
    for seed, h in ((1, 40.0), (2, 45.0)):
        _eval(root, "velocity_flat_hybrid", seed, "none", mean_return=h)
    verdict, text = R.claim_proposed_beats_hybrid(R.load_metrics(root))
    assert verdict == "unclear (only where measured; one seed: no interval; the means agree with the paper)"
    assert "1 vs 2 seeds: no interval" in text


def test_an_interval_against_the_paper_outweighs_one_seed_comparisons():
    against = C.Comparison("not supported", False, "", "not supported")
    agree, disagree = C._no_interval("supported", ""), C._no_interval("not supported", "")
    assert C.verdict([against, agree], 2) == "not supported"
    assert C.verdict([agree, disagree], 2) == \
        "unclear (one seed: no interval; the means partly agree with the paper (1 of 2 comparisons))"


def test_an_unclear_verdict_says_which_way_the_means_point_with_or_without_an_interval():
    straddle_against = C.Comparison("unclear", False, "", "not supported")  # interval across 0, mean below
    agree, disagree = C._no_interval("supported", ""), C._no_interval("not supported", "")
    assert C.verdict([straddle_against, disagree, disagree, agree], 4) == (
        "unclear (an interval straddles no effect; one seed: no interval; "
        "the means partly agree with the paper (1 of 4 comparisons))")
    assert C.verdict([straddle_against], 1) == \
        "unclear (an interval straddles no effect; the means go against the paper)"
    supported = C.Comparison("supported", False, "", "supported")
    assert C.verdict([supported, C.Comparison("unclear", False, "", "supported")], 2) == \
        "unclear (an interval straddles no effect; the means agree with the paper)"


def test_a_margin_claim_is_supported_past_its_margin_and_refuted_only_past_no_effect():
    # claim 4: ratio >= 1.05 to support, < 1.0 (no effect) to refute.
    # 1.02, 1.025, 1.03: mean 1.025, s 0.005, half 4.303 * 0.005 / sqrt(3) = 0.0124: [1.0126, 1.0374],
    # short of the margin but on the paper's side of 1: unclear, not refuted
    between = C.compare_to([1.02, 1.025, 1.03], "ratio", 1.05, +1, no_effect=1.0)
    assert between.outcome == "unclear" and "[1.013, 1.037]" in between.text and "refuted below 1" in between.text
    assert C.compare_to([1.02, 1.025, 1.03], "ratio", 1.05, +1).outcome == "not supported"  # no margin
    # 0.93, 0.95, 0.97: s 0.02, half 0.0497: [0.9003, 0.9997], entirely below 1
    assert C.compare_to([0.93, 0.95, 0.97], "ratio", 1.05, +1, no_effect=1.0).outcome == "not supported"
    assert C.compare_to([1.10, 1.11, 1.12], "ratio", 1.05, +1, no_effect=1.0).outcome == "supported"
    # the same rule the other way: claimed below 0.1, refuted only above 0.2
    assert S.interval_verdict(S.Interval(3, 0.15, 0.02), 0.1, -1, 0.2) == "unclear"
    assert S.interval_verdict(S.Interval(3, 0.25, 0.02), 0.1, -1, 0.2) == "not supported"
    assert S.interval_verdict(S.Interval(3, 0.05, 0.02), 0.1, -1, 0.2) == "supported"


def test_identical_seeds_give_no_interval_rather_than_a_decisive_zero_width_one():
    # two seeds of 0.4 each: s = 0, so the t interval [0.4, 0.4] would "exclude" 0.1 however few seeds
    cmp = C.compare_to([0.4, 0.4], "dash flat", 0.1, +1)
    assert (cmp.outcome, cmp.one_seed, cmp.point) == ("unclear", True, "supported")
    assert cmp.text == "dash flat above 0.1: 2 seeds without spread, no interval"
    g = C.compare_groups([2.0, 2.0], [1.0, 1.0], "a − b")
    assert g.outcome == "unclear" and g.text == "a − b +1.000 (2 vs 2 seeds without spread: no interval)"
    assert C.compare_groups([2.0], [1.0, 1.5], "a − b").text == "a − b +0.750 (1 vs 2 seeds: no interval)"


def test_a_margin_claim_short_of_its_margin_still_points_the_papers_way():
    # one seed at ratio 1.03: contact above flight, short of 1.05: unclear, and the means agree
    cmp = C.compare_to([1.03], "ratio", 1.05, +1, no_effect=1.0)
    assert (cmp.outcome, cmp.point) == ("unclear", "supported")
    assert C.compare_to([0.98], "ratio", 1.05, +1, no_effect=1.0).point == "not supported"
    assert C.compare_to([1.03], "ratio", 1.05, +1).point == "not supported"  # no margin: read at the threshold


def test_claims_resting_on_a_policy_that_breaks_a_bound_carry_its_mark(tmp_path):
    root = tmp_path / "runs"
    _eval(root, "dash_flat_proposed", 1, "none", mean_w_torque=0.4, **_sane(5.8, sanity_violations=["real_speed_m_s"]))
    _eval(root, "velocity_flat_proposed", 1, "none", mean_w_torque=0.05, **_sane(0.5))
    _, text = C.claim_w_tau(pd.DataFrame(), R.load_metrics(root))
    assert "velocity flat 0.050, velocity uneven n/a, dash flat 0.400†" in text
    steps = 40
    tr = pd.DataFrame({"robot": 0, "step": range(steps), "w_torque": 0.5,
                       **{f"contact_{leg}": [i % 2 == 0 for i in range(steps)] for leg in R.LEGS}})
    _, marked, _ = C.claim_contact(tr, "†")
    _, plain, _ = C.claim_contact(tr)
    assert marked.endswith("(† these traces are of a dash policy that breaks a physics sanity bound: see the tables)")
    assert "†" not in plain


def test_a_claim_is_not_supported_if_any_comparison_is_and_unclear_beats_supported():
    ok, bad, unsure = (C.Comparison("supported", False, "", "supported"),
                       C.Comparison("not supported", False, "", "not supported"),
                       C.Comparison("unclear", False, "", "supported"))
    assert C.verdict([ok, ok], 2) == "supported"
    assert C.verdict([ok, unsure], 2).startswith("unclear (an interval straddles no effect")
    assert C.verdict([ok, unsure, bad], 3) == "not supported"
    assert C.verdict([ok, None], 2) == "supported (only where measured)"
    assert C.verdict([None], 1) == "not measured"


def test_no_torque_claim_pairs_the_seeds_of_the_same_policies(tmp_path):
    root = tmp_path / "runs"
    # vx with - without: 1.0, 1.1, 0.9 -> interval above 0; air time 0.05, -0.05, 0.0 -> straddles 0
    for seed, (vx, vx0, air, air0) in enumerate([(2.0, 1.0, 0.20, 0.15), (2.1, 1.0, 0.15, 0.20),
                                                 (1.9, 1.0, 0.2, 0.2)], start=1):
        _eval(root, "dash_flat_proposed", seed, "none", mean_vx=vx, mean_air_time=air)
        _eval(root, "dash_flat_proposed", seed, "no_torque", mean_vx=vx0, mean_air_time=air0, ablation="no_torque")
    verdict, text = R.claim_no_torque(R.load_metrics(root))
    assert verdict == "unclear (an interval straddles no effect; the means partly agree with the paper (1 of 2 comparisons))"
    assert "95% paired t interval" in text and "over seeds 1, 2, 3 (unclear)" in text


# --------------------------------------------------------------------------- sanity marks
@pytest.fixture
def dash_tree(tmp_path) -> Path:
    root = tmp_path / "runs"
    # proposed breaks the speed bound (10.8 m/s > 4) in seed 1 only; hybrid has figures, all inside;
    # position_only is an old metrics.json without figures
    _eval(root, "dash_flat_proposed", 1, "none", mean_return=398.0,
          **_sane(10.8, sanity_violations=["real_speed_m_s"]))
    _eval(root, "dash_flat_proposed", 2, "none", mean_return=390.0, **_sane(3.0))
    _eval(root, "dash_flat_hybrid", 1, "none", mean_return=300.0, fall_rate=0.25, **_sane(2.5, net_speed_m_s=0.8))
    _eval(root, "dash_flat_position_only", 1, "none", mean_return=150.0)
    return root


def test_a_cell_whose_policy_breaks_a_bound_is_marked_and_one_inside_is_not(dash_tree):
    m = R.load_metrics(dash_tree)
    t4 = R.make_table4(m)
    r = t4.loc["flat"]
    assert r["proposed_sanity"] == "seed 1: real_speed_m_s 10.800 > 4.000"
    assert r["hybrid_sanity"] == "ok"
    assert r["position_only_sanity"] == R.MISSING and r["position_only_real_speed"] == R.MISSING
    assert r["proposed_real_speed"] == pytest.approx(6.9)  # (10.8 + 3.0) / 2
    md = R.table4_markdown(t4, m)
    row = next(line for line in md.splitlines() if line.startswith("| flat | 394.00"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[1].startswith("394.00 ± ") and cells[1].endswith("† / 80.90")  # proposed: marked
    assert cells[7] == "300.00 / 35.65" and cells[8] == "0.250" and cells[9] == "2.500"  # hybrid: not marked
    assert cells[13] == "150.00" and cells[15] == "—"  # position_only: no figures, no mark
    assert "- † dash / flat / proposed: seed 1: real_speed_m_s 10.800 > 4.000" in md
    seeds = T.seeds4(m)
    assert list(seeds.loc[seeds.controller == "proposed", "sanity"]) == ["seed 1: real_speed_m_s 10.800 > 4.000", "ok"]


def test_the_dash_seed_table_shows_a_circling_policys_net_speed_beside_its_real_speed(dash_tree):
    seeds = T.seeds4(R.load_metrics(dash_tree)).set_index("controller")
    assert seeds.loc["hybrid", "real_speed"] == 2.5 and seeds.loc["hybrid", "net_speed"] == 0.8
    assert seeds.loc["position_only", "net_speed"] == R.MISSING  # an old metrics.json: no figure
    md = T.seeds_markdown(T.seeds4(R.load_metrics(dash_tree)), T.T4_KEYS)
    assert "net speed [m/s]" in md.splitlines()[0]
    assert "| flat | hybrid | seed 1 | 300.00 | 0.250 | 2.500 | 0.800 |" in md


def test_build_writes_sanity_columns_per_seed_csv_and_the_sanity_page_the_readme_links(dash_tree, tmp_path):
    out = tmp_path / "results"
    R.build(dash_tree, out)
    csv = pd.read_csv(out / "table4.csv", index_col=0)
    assert csv.loc["flat", "hybrid_sanity"] == "ok" and "real_speed_m_s" in csv.loc["flat", "proposed_sanity"]
    seeds = pd.read_csv(out / "table4_seeds.csv")
    assert len(seeds) == 4 and set(seeds.columns) >= {"seed", "return", "fall_rate", "real_speed", "sanity"}
    readme, sanity = (out / "README.md").read_text(), (out / "sanity.md").read_text()
    assert "3 of 4 evaluations carry the figures" in sanity
    assert "- dash / flat / proposed, seed 1, eval/none (eval seed 12345): † real_speed_m_s 10.800 > 4" in sanity
    assert "dash / flat / hybrid, seed 1" not in sanity
    assert ("1 of 4 evaluations of the tables breaks a physics sanity bound (†; cells: dash / flat / proposed):"
            " [sanity.md](sanity.md) lists each.") in readme


def test_the_sanity_count_and_page_cover_every_evidence_set_not_only_the_tables(dash_tree, tmp_path):
    from experiments import plan

    mp = plan.SETTINGS["motor_physics"].run_name("dash", "flat", "proposed")
    _eval(dash_tree, mp, 1, "none", mean_return=250.0, **_sane(6.5, sanity_violations=["real_speed_m_s"]))
    _eval(dash_tree, mp, 1, "none_pybullet", mean_return=200.0, **_sane(3.5))
    out = tmp_path / "results"
    R.build(dash_tree, out)
    readme, sanity = (out / "README.md").read_text(), (out / "sanity.md").read_text()
    assert ("1 of 4 evaluations of the tables breaks a physics sanity bound (†; cells: dash / flat / proposed);"
            " (b) motor_physics in MuJoCo: 1 of 1; (c) motor_physics in PyBullet: 0 of 1:"
            " [sanity.md](sanity.md) lists each.") in readme
    mujoco = sanity.split("## (b) motor_physics in MuJoCo")[1].split("## (c)")[0]
    assert "dash / flat / proposed, seed 1, eval/none (eval seed 12345): † real_speed_m_s 6.500 > 4" in mujoco
    assert "None of those breaks a bound." in sanity.split("## (c) motor_physics in PyBullet")[1]


# --------------------------------------------------------------------------- loading
def test_loading_reads_a_tree_of_fake_runs_and_ignores_what_is_not_a_run(tmp_path):
    root = tmp_path / "runs"
    run = root / "velocity_flat_proposed" / "seed3"
    run.mkdir(parents=True)
    (run / "summary.json").write_text(json.dumps({"scale": "paper", "commit": "abc", "iterations": 10}))
    _eval(root, "velocity_flat_proposed", 3, "none", mean_return=40.0)
    _eval(root, "velocity_flat_proposed", 3, "none_cmd1_0_0", mean_return=45.0, command=[1.0, 0.0, 0.0])
    (root / "notes" / "seed1").mkdir(parents=True)           # not a <task>_<terrain>_<controller> directory
    (root / "velocity_flat_proposed" / "old").mkdir()         # not a seed directory
    (root / "velocity_flat_proposed" / "seed3" / "eval" / "broken").mkdir()  # no metrics.json
    assert list(R.find_runs(root)[["task", "terrain", "controller", "seed"]].itertuples(index=False, name=None)) \
        == [("velocity", "flat", "proposed", 3)]
    s = R.load_summaries(root)
    assert len(s) == 1 and s.loc[0, "iterations"] == 10 and s.loc[0, "seed"] == 3
    m = R.load_metrics(root)
    assert sorted(m["protocol"]) == ["none", "none_cmd1_0_0"]  # evaluate.py's tag, from ablation and command
    assert not m["has_sanity"].any()
    assert R.metric(m, "velocity", "flat", "proposed", "mean_return") == (40.0, 1)
    assert R.metric(m, "velocity", "flat", "proposed", "mean_return", "none_cmd1_0_0") == (45.0, 1)


def test_the_mpc_seeds_are_its_evaluation_seeds(tmp_path):
    root = tmp_path / "runs"
    # three evaluations of one MPC cell, eval seeds 12345, 7 and 99 (one under another directory name)
    _eval(root, "velocity_flat_mpc", 1, "none", mean_return=57.0)
    _eval(root, "velocity_flat_mpc", 1, "none_seed7", mean_return=55.0, eval_seed=7)
    _eval(root, "velocity_flat_mpc", 2, "none", mean_return=56.0, eval_seed=99)
    # a trained policy's seed is its training seed: two eval seeds of seed 1 average into one value
    _eval(root, "velocity_flat_proposed", 1, "none", mean_return=50.0)
    _eval(root, "velocity_flat_proposed", 1, "none_seed7", mean_return=52.0, eval_seed=7)
    m = R.load_metrics(root)
    st = R.seed_table(m, "velocity", "flat", "mpc")
    assert list(st["unit"]) == [7, 99, 12345] and set(st["unit_kind"]) == {"eval seed"}
    t3 = R.make_table3(m)
    # 55, 56, 57: mean 56, s 1, half 4.303 / sqrt(3) = 2.484
    assert t3.loc["flat", "mpc_seeds"] == 3 and t3.loc["flat", "mpc_return_ci95"] == pytest.approx(2.484, abs=1e-3)
    assert t3.loc["flat", "proposed_seeds"] == 1 and t3.loc["flat", "proposed_return"] == pytest.approx(51.0)
    assert "| flat | mpc | eval seed 7 | 55.00 |" in R.table3_markdown(t3, m)


def test_each_seed_row_names_the_commits_its_evaluations_ran_at(tmp_path):
    root = tmp_path / "runs"
    _eval(root, "velocity_flat_joint_pd", 1, "none", mean_return=57.0,
          commit="49597f41aff617a32e28c4ba8da255131fe2a826")
    _eval(root, "velocity_flat_joint_pd", 2, "none", mean_return=55.0, commit="2cd72632b70ff9de-dirty")
    out = tmp_path / "results"
    R.build(root, out)
    seeds = pd.read_csv(out / "table_extra_seeds.csv").set_index("seed")
    assert seeds.loc[1, "commit"] == "49597f4" and seeds.loc[2, "commit"] == "2cd7263-dirty"
    md = (out / "table_extra.md").read_text()
    assert "| flat | joint_pd | seed 1 | 57.00 |" in md and md.splitlines()[-1].startswith(
        f"Made by `python -m experiments.report --runs {root} --out {out}` from the run files;")


def test_the_verdict_sentence_counts_the_claims_by_their_verdicts():
    from experiments.report.summary import verdict_sentence

    claims = [(1, "a", "not supported"), (2, "b", "supported"), (3, "c", "unclear (one seed: no interval)"),
              (4, "d", "supported (only where measured)"), (5, "e", "not measured")]
    assert verdict_sentence(claims) == (
        "The reproduction confirms the paper in part: of its five claims our runs support two (claims 2, 4),"
        " contradict one (claim 1), leave one unclear (claim 3) and have not measured one (claim 5).")
    assert verdict_sentence([(1, "a", "supported"), (2, "b", "supported")]).startswith(
        "The reproduction confirms the paper: of its two claims our runs support two (claims 1, 2), contradict none")


def test_the_claims_table_shortens_a_verdict_to_its_word_and_where_the_means_point():
    from experiments.report.summary import short_verdict

    assert short_verdict("not supported") == "not supported"
    assert short_verdict("unclear (an interval straddles no effect; the means partly agree with the paper"
                         " (2 of 3 comparisons))") == "unclear (the means agree in 2 of 3)"
    assert short_verdict("unclear (one seed: no interval; the means go against the paper)") == \
        "unclear (the means go against)"
    assert short_verdict("supported") == "supported"
    # some cells not run: the table keeps the qualifier rather than pass for a full support
    assert short_verdict("supported (only where measured)") == "supported (only where measured)"
