"""experiments.report on hand-made run directories, and experiments.render on an untrained policy."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from experiments import report as R

PNG = b"\x89PNG\r\n\x1a\n"
LEGS = ("FR", "FL", "RR", "RL")


def _metrics(**kw) -> dict:
    base = {"mean_return": 0.0, "return_std": 1.0, "fall_rate": 0.0, "vx_rmse": 0.5, "vy_rmse": 0.1,
            "wz_rmse": 0.1, "mean_vx": 0.5, "mean_air_time": 0.1, "num_episodes": 2, "episode_s": 20.0,
            "ablation": "none", "checkpoint": None, "eval_seed": 12345, "command": None, "commit": "abc"}
    base.update(kw)
    return base


def _write_eval(run: Path, tag: str, metrics: dict, traces: pd.DataFrame | None = None) -> None:
    d = run / "eval" / tag
    d.mkdir(parents=True)
    (d / "metrics.json").write_text(json.dumps(metrics))
    pd.DataFrame({"robot": [0], "cmd_vx": [1.0], "cmd_vy": [0.0], "cmd_wz": [0.0], "return": [1.0],
                  "length_s": [20.0], "fell": [False], "mean_vx": [0.5], "vx_rmse": [0.1]}
                 ).to_csv(d / "episodes.csv", index=False)
    if traces is not None:
        traces.to_csv(d / "traces.csv", index=False)


def _write_training(run: Path, w_pos: float, w_tau: float | None, seed: int = 1) -> None:
    run.mkdir(parents=True, exist_ok=True)
    steps = np.arange(0, 1000, 100)
    cols = {"env_step": steps, "joint_position": np.full(10, w_pos), "ik": np.full(10, 1 - w_pos)}
    if w_tau is not None:
        cols.update(torque=np.linspace(0.5, w_tau, 10), pd=1 - np.linspace(0.5, w_tau, 10))
    pd.DataFrame(cols).to_csv(run / "weights.csv", index=False)
    (run / "summary.json").write_text(json.dumps({
        "command": "python -m a1_softmix.train ...", "scale": "paper", "seed": seed, "commit": "abc",
        "num_envs": 256, "iterations": 2000, "wall_s_this_session": 100.0, "final_mean_reward": 1.0,
        "final_mean_weights": {}}))


def _dash_traces(torque: bool, n_robots: int = 2, steps: int = 300) -> pd.DataFrame:
    """A bound: front pair down, all feet in the air, rear pair down (0.1 s each);
    w_torque 0.6 while a foot is down, 0.2 in the flight phase (0 without torque)."""
    rows = []
    for r in range(n_robots):
        for k in range(steps):
            phase = (k // 5) % 3
            c = {"FR": phase == 0, "FL": phase == 0, "RR": phase == 2, "RL": phase == 2}
            w = (0.2 if phase == 1 else 0.6) if torque else 0.0
            rows.append({"robot": r, "step": k, "t_s": round((k + 1) * 0.02, 4), "w_joint_position": 0.7,
                         "w_ik": 0.3, "w_torque": w, "w_pd": 1 - w,
                         **{f"contact_{leg}": int(c[leg]) for leg in LEGS},
                         "vx": (1.0 if torque else 0.6) + 0.1 * np.sin(k / 5 + r), "vy": 0.0, "vz": 0.0, "wz": 0.0})
    return pd.DataFrame(rows)


@pytest.fixture
def runs(tmp_path) -> Path:
    root = tmp_path / "runs"
    # velocity flat: all three; velocity uneven: proposed only
    _write_training(root / "velocity_flat_proposed" / "seed1", 0.5, 0.02)
    _write_eval(root / "velocity_flat_proposed" / "seed1", "none",
                _metrics(mean_return=40.0, fall_rate=0.25, vx_rmse=0.3, mean_w_torque=0.03))
    _write_training(root / "velocity_flat_hybrid" / "seed1", 0.5, None)
    _write_eval(root / "velocity_flat_hybrid" / "seed1", "none", _metrics(mean_return=20.0, fall_rate=0.5))
    _write_eval(root / "velocity_flat_mpc" / "seed1", "none", _metrics(mean_return=50.0, vx_rmse=0.1))
    _write_training(root / "velocity_uneven_proposed" / "seed1", 0.5, 0.05)
    _write_eval(root / "velocity_uneven_proposed" / "seed1", "none", _metrics(mean_return=30.0))
    # dash: proposed with two seeds (returns 60 and 80), hybrid, ablation of seed 1
    for seed, ret in ((1, 60.0), (2, 80.0)):
        run = root / "dash_flat_proposed" / f"seed{seed}"
        _write_training(run, 0.8, 0.4, seed)
        _write_eval(run, "none", _metrics(mean_return=ret, mean_vx=1.0, mean_air_time=0.2),
                    _dash_traces(True) if seed == 1 else None)
    _write_eval(root / "dash_flat_proposed" / "seed1", "no_torque",
                _metrics(mean_return=30.0, mean_vx=0.6, mean_air_time=0.15, ablation="no_torque"),
                _dash_traces(False))
    _write_eval(root / "dash_flat_hybrid" / "seed1", "none", _metrics(mean_return=35.0, mean_vx=0.4))
    (root / "notes").mkdir()  # not a run directory: ignored
    return root


def test_table3_numbers_ratios_and_not_run(runs):
    t3 = R.make_table3(R.load_metrics(runs))
    f, u = t3.loc["flat"], t3.loc["uneven"]
    assert f["proposed_return"] == pytest.approx(40.0)
    assert f["proposed_return_paper"] == 55.53 and f["hybrid_return_paper"] == 39.58 and f["mpc_return_paper"] == 64.36
    assert u["proposed_return_paper"] == 44.51 and u["hybrid_return_paper"] == 24.13 and u["mpc_return_paper"] == 62.63
    assert f["proposed_over_mpc"] == pytest.approx(40 / 50)
    assert f["hybrid_over_proposed"] == pytest.approx(20 / 40)
    assert f["proposed_over_mpc_paper"] == pytest.approx(55.53 / 64.36)
    assert f["hybrid_over_proposed_paper"] == pytest.approx(39.58 / 55.53)
    assert f["proposed_fall_rate"] == pytest.approx(0.25) and f["mpc_vx_rmse"] == pytest.approx(0.1)
    assert u["proposed_return"] == pytest.approx(30.0)
    for col in ("hybrid_return", "mpc_return", "mpc_fall_rate", "proposed_over_mpc", "hybrid_over_proposed"):
        assert u[col] == R.NOT_RUN
    assert u["proposed_over_mpc_paper"] == pytest.approx(44.51 / 62.63)


def test_table4_mean_over_seeds_and_ratio(runs):
    t4 = R.make_table4(R.load_metrics(runs))
    r = t4.loc["flat"]
    assert r["proposed_return"] == pytest.approx(70.0) and r["proposed_seeds"] == 2
    assert r["proposed_return_paper"] == 80.9 and r["hybrid_return_paper"] == 35.65
    assert r["proposed_over_hybrid"] == pytest.approx(70 / 35)
    assert r["proposed_over_hybrid_paper"] == pytest.approx(80.9 / 35.65)
    assert "position_only_return" not in t4  # not run: no column
    # two seeds, 60 and 80: s = 14.142, t_{0.975,1} = 12.706, half-width 12.706 * 14.142 / sqrt(2) = 127.06
    assert r["proposed_return_ci95"] == pytest.approx(127.062, abs=1e-3)
    assert "| 70.00 ± 127.06 / 80.90 |" in R.table4_markdown(t4)


def test_contact_vs_flight_hand_made():
    tr = pd.DataFrame({
        "robot": [0, 0, 0, 0], "step": [0, 1, 2, 3], "t_s": [0.02, 0.04, 0.06, 0.08],
        "w_torque": [0.8, 0.2, 0.8, 0.2],
        "contact_FR": [1, 0, 1, 0], "contact_FL": [1, 1, 0, 0],
        "contact_RR": [0, 0, 0, 0], "contact_RL": [1, 1, 1, 1],
    })
    s = R.contact_vs_flight(tr)
    # contact pairs: 0.8 x3, 0.2 x2, 0.8 x2, 0.2 x1 -> 4.6 / 8; flight: 0.8, 0.2 x2, 0.8 x2, 0.2 x3 -> 3.4 / 8
    assert s["mean_contact"] == pytest.approx(4.6 / 8)
    assert s["mean_flight"] == pytest.approx(3.4 / 8)
    assert (s["n_contact"], s["n_flight"]) == (8, 8)
    assert (s["robots_contact_higher"], s["robots_compared"]) == (1, 1)
    verdict, text, _ = R.claim_contact(tr)
    assert verdict == "unclear (one seed: no interval; the means agree with the paper)" and "0.5750" in text and "0.4250" in text
    air = R.air_times_from_traces(tr)  # FR: one 1-step flight ending in touchdown; the others none
    assert list(air["leg"]) == ["FR"] and air["air_s"].iloc[0] == pytest.approx(0.02)


def test_build_writes_tables_figures_readme(runs, tmp_path):
    out = tmp_path / "results"
    res = R.build(runs, out)
    for name in ("fig_tables.png", "fig3_w_pos.png", "fig4_w_tau.png", "fig5_dash_torque_weight_contacts.png",
                 "fig6_no_torque_ablation.png"):
        assert (out / name).read_bytes()[:8] == PNG, name
        assert res["figures"][name][0]
    csv3 = (out / "table3.csv").read_text()
    assert "not run" in csv3 and "55.53" in csv3
    assert pd.read_csv(out / "table4.csv", index_col=0).loc["flat", "proposed_return_paper"] == 80.9
    verdicts = {num: v for num, _, v, _ in res["claims"]}
    # one seed on a side: no interval, so unclear, with the way the means point
    agree = "one seed: no interval; the means agree with the paper"
    assert verdicts[1] == f"unclear (only where measured; {agree})"  # uneven has no MPC and no hybrid
    assert verdicts[2] == f"unclear (only where measured; {agree})"  # 40 > 20, 70 > 35; uneven hybrid not run
    assert verdicts[3] == f"unclear ({agree})"  # velocity final w_tau 0.02 / 0.05, dash 0.4 (2 seeds)
    assert verdicts[4] == f"unclear ({agree})"  # contact 0.6 vs flight (4 x 0.6 + 4 x 0.2) / 8
    assert res["contact"]["mean_contact"] == pytest.approx(0.6)
    assert res["contact"]["mean_flight"] == pytest.approx(0.4)
    assert verdicts[5] == f"unclear ({agree})"  # vx 1.0 -> 0.6, air 0.2 -> 0.15 (seed 1 only)
    readme = (out / "README.md").read_text()
    assert "![" in readme and "fig6_no_torque_ablation.png" in readme
    # one row per cell: return, the paper's, fall rate, real speed (— : the fixture's metrics.json
    # predate the sanity figures), vx RMSE, seeds
    assert "| flat | proposed | 40.00 | 55.53 | 0.250 | — | 0.300 | 1 |" in readme
    assert "| uneven | MPC | not run | 62.63 | — | — | — | 0 |" in readme
    # two seeds with, one without: quoted over the common one, in the claims table and in claims.md
    assert "mean vx 1.000 → 0.600 m/s, air time 0.200 → 0.150 s (seed 1)" in readme
    assert "mean vx 1.000 -> 0.600 m/s" in (out / "claims.md").read_text()


def test_readme_keeps_setup_tables_figures_claims_and_the_run_lists_go_to_runs_md(runs, tmp_path):
    out = tmp_path / "results"
    R.build(runs, out)
    readme, runs_md = (out / "README.md").read_text(), (out / "runs.md").read_text()
    # The per-run provenance (every training and evaluation, with its commit) lives in runs.md.
    assert "Training runs (summary.json" in runs_md and "Evaluations (metrics.json" in runs_md
    assert "Final training weights" in runs_md
    assert "Training runs (summary.json" not in readme and "Evaluations (metrics.json" not in readme
    assert "[runs.md](runs.md)" in readme
    for section in ("## The paper's claims", "## Table III: velocity tracking", "## Table IV: dash on flat ground",
                    "## Setup", "## Figures"):
        assert section in readme, section
    assert "[claims.md](claims.md)" in readme and "[table3.md](table3.md)" in readme


def test_the_pages_name_the_command_that_made_them_and_it_parses_back_to_the_same_arguments(tmp_path):
    import shlex

    from experiments.report.build import parser

    out, legacy = tmp_path / "results", tmp_path / "legacy"
    R.build(tmp_path / "nothing_here", out, legacy, "smoke")
    line = next(ln for ln in (out / "runs.md").read_text().splitlines() if ln.startswith("Made by"))
    cmd = line.split("`")[1]
    assert cmd in (out / "README.md").read_text()
    argv = shlex.split(cmd)
    assert argv[:3] == ["python", "-m", "experiments.report"]
    a = parser().parse_args(argv[3:])
    assert (a.runs, a.out, a.legacy, a.scale) == (tmp_path / "nothing_here", out, legacy, "smoke")


def test_missing_runs_do_not_crash(tmp_path):
    out = tmp_path / "results"
    res = R.build(tmp_path / "nothing_here", out)
    assert not any(ok for ok, _ in res["figures"].values())
    assert not list(out.glob("*.png"))
    t3 = pd.read_csv(out / "table3.csv", index_col=0)
    assert (t3["proposed_return"] == "not run").all() and (t3["mpc_return"] == "not run").all()
    assert all(v == "not measured" for _, _, v, _ in res["claims"])
    assert "not run" in (out / "README.md").read_text()


def test_readme_links_the_history_in_status_md_without_copying_it(tmp_path):
    out = tmp_path / "results"
    out.mkdir()
    (out / "STATUS.md").write_text("## Status (today)\n\nretraining.\n\n## History\n\nold runs.\n")
    R.build(tmp_path / "nothing_here", out)
    readme = (out / "README.md").read_text()
    assert "retraining." not in readme and "old runs." not in readme and "## History" not in readme
    assert "[STATUS.md](STATUS.md)" in readme


def test_the_readme_opens_with_the_verdict_and_states_each_footnote_once_on_one_page(runs, tmp_path):
    from experiments.report.tables import CI_NOTE

    out = tmp_path / "results"
    R.build(runs, out)
    readme = (out / "README.md").read_text()
    lines = readme.splitlines()
    # the robust answer first (no motor-physics run here), then the tables' verdict
    assert lines[2] == ("**Under the A1's motor physics in both engines (motor_physics): no claim is measured yet"
                        ", with 0 of its 36 planned trainings evaluated (progress.md).**")
    assert lines[4] == ("The tables (PyBullet, the idealised a1_motor, 3 seeds): the reproduction does not confirm the"
                        " paper: of its five claims our runs support none, contradict none and leave five unclear"
                        " (claims 1, 2, 3, 4, 5).")
    assert len(lines) <= 160
    assert readme.count(CI_NOTE) == 1 and readme.count("the policy breaks a physics sanity bound") == 1
    assert "| # | claim | the paper's evidence | ours (seed means) | verdict |" in readme


def test_a_smoke_report_says_it_is_a_pipeline_check_and_gives_no_verdict(runs, tmp_path, capsys):
    out = tmp_path / "results"
    (out).mkdir()
    (out / "claims.md").write_text("stale")
    R.build(runs, out, scale="smoke")
    readme = (out / "README.md").read_text()
    assert readme.splitlines()[2].startswith("> **Pipeline check, not evidence.** This page was made at scale smoke")
    assert "## The paper's claims" not in readme
    assert not any(w in readme for w in ("supported", "unclear", "does not confirm"))
    assert not (out / "claims.md").exists()
    printed = capsys.readouterr().out
    assert printed.startswith("Pipeline check, not evidence.")
    assert "pipeline check: no claim verdicts at this scale" in printed and "claim (1)" not in printed


def test_a_run_still_training_is_labelled_in_progress_with_the_setup_of_its_hydra_config(tmp_path):
    from experiments.report.runs import load_training

    for name, cfg in (("velocity_uneven_proposed", "train: {recipe: isaacgymenvs}\nactuator: {name: a1_motor}\n"),
                      ("velocity_flat_proposed", "train: {num_steps_per_env: 24}\n")):  # before recipes
        run = tmp_path / name / "seed1"
        (run / ".hydra").mkdir(parents=True)
        (run / ".hydra" / "config.yaml").write_text(cfg)
        (run / "training.csv").write_text("iteration,action_std\n0,1.0\n")
    labels = load_training(tmp_path).groupby("terrain").setup.first()
    assert labels.to_dict() == {"uneven": "isaacgymenvs, a1_motor, in progress", "flat": "legged_gym, ideal, in progress"}


def test_render_writes_gif(tmp_path):
    import imageio.v3 as iio

    from experiments import render
    from tests.conftest import exported_policy

    ckpt = exported_policy(tmp_path / "policy.pt")
    gif = tmp_path / "x.gif"
    render.main(["--checkpoint", str(ckpt), "--task", "velocity", "--terrain", "flat",
                 "--controller", "joint_pd", "--out", str(gif), "--seconds", "0.2"])
    frames = iio.imread(gif)
    assert frames.shape == (5, render.HEIGHT, render.WIDTH, 3)  # 10 policy steps, every 2nd
    assert frames.std() > 0  # not a blank image


def test_unfinished_run_is_drawn_but_kept_out_of_final_weights_and_claims(runs):
    unfinished = runs / "dash_flat_hybrid" / "seed1"
    _write_training(unfinished, 0.9, None)
    (unfinished / "summary.json").unlink()  # training still running
    weights = R.load_weights(runs)
    curves = R.weight_curves(weights, R.W_POS)
    assert not curves[("dash", "flat", "hybrid", 1)]["finished"].iloc[0]
    assert ("dash", "flat", "hybrid") not in curves
    assert curves[("velocity", "flat", "proposed")]["finished"].iloc[0]
    fw = R.final_weights(weights)
    assert not ((fw.task == "dash") & (fw.controller == "hybrid")).any()
    assert R.final_weight(fw, "dash", "flat", "proposed", R.W_POS) == pytest.approx(0.8)


def test_w_tau_claim_is_refuted_by_velocity_runs_alone(tmp_path):
    root = tmp_path / "runs"
    _write_training(root / "velocity_flat_proposed" / "seed1", 0.2, 0.36)
    fw = R.final_weights(R.load_weights(root))
    verdict, text = R.claim_w_tau(fw, R.load_metrics(root))
    assert verdict == "unclear (only where measured; one seed: no interval; the means go against the paper)"
    assert "velocity flat 0.360" in text and "dash flat n/a" in text
    # a second seed at 0.40: 0.38 ± 12.706 * 0.0283 / sqrt(2) = 0.254, [0.126, 0.634], above 0.1
    _write_training(root / "velocity_flat_proposed" / "seed2", 0.2, 0.40, seed=2)
    verdict, text = R.claim_w_tau(R.final_weights(R.load_weights(root)), R.load_metrics(root))
    assert verdict == "not supported" and "[0.126, 0.634]" in text
    shutil.rmtree(root / "velocity_flat_proposed" / "seed2")
    _write_training(root / "velocity_flat_proposed" / "seed1", 0.2, 0.05)
    verdict, _ = R.claim_w_tau(R.final_weights(R.load_weights(root)), R.load_metrics(root))
    assert verdict == "unclear (only where measured; one seed: no interval; the means agree with the paper)"


def test_a_row_written_twice_by_an_interrupted_run_is_one_seed(tmp_path):
    root = tmp_path / "runs"
    run = root / "velocity_flat_proposed" / "seed1"
    _write_training(run, 0.5, 0.3)
    w = pd.read_csv(run / "weights.csv")
    pd.concat([w.iloc[:5], w.iloc[[4]].assign(torque=0.9), w.iloc[5:]]).to_csv(run / "weights.csv", index=False)
    c = R.weight_curves(R.load_weights(root), R.W_TAU)[("velocity", "flat", "proposed")]
    assert c["seeds"].max() == 1 and len(c) == 10
    assert c.loc[c.env_step == 400, "mean"].item() == pytest.approx(0.9)






def test_weight_curve_over_seeds_is_their_mean_with_a_min_to_max_band(tmp_path):
    root = tmp_path / "runs"
    for seed, w_pos in ((1, 0.1), (2, 0.2), (3, 0.9)):  # mean ± sd would not be min-max
        _write_training(root / "velocity_flat_proposed" / f"seed{seed}", w_pos, 0.3, seed=seed)
    c = R.weight_curves(R.load_weights(root), R.W_POS)[("velocity", "flat", "proposed")]
    assert (c["seeds"] == 3).all()
    np.testing.assert_allclose(c["mean"], 0.4)
    np.testing.assert_allclose(c["min"], 0.1)
    np.testing.assert_allclose(c["max"], 0.9)


def test_dash_speed_over_seeds_is_the_mean_of_each_seeds_robot_mean_and_figs_5_6_draw_every_seed(tmp_path):
    def tr(seed, vx_by_robot, steps):  # robot r runs steps[r] steps at vx_by_robot[r]
        return pd.DataFrame([dict(robot=r, step=k, t_s=0.02 * (k + 1), vx=v, seed=seed)
                             for r, (v, n) in enumerate(zip(vx_by_robot, steps)) for k in range(n)])

    # seed 1: robots at 1 and 3 m/s (mean 2); seed 2: 4 m/s, then only 6 m/s after step 2 ...
    traces = {1: tr(1, (1.0, 3.0), (3, 3)), 2: tr(2, (4.0, 6.0), (2, 3)), 3: tr(3, (0.5,), (2,))}
    s = R.speed_over_seeds(traces).set_index("t_s")
    np.testing.assert_allclose(s["mean"].to_numpy(), [(2 + 5 + 0.5) / 3, (2 + 5 + 0.5) / 3, (2 + 6) / 2])
    np.testing.assert_allclose(s["min"].to_numpy(), [0.5, 0.5, 2.0])
    np.testing.assert_allclose(s["max"].to_numpy(), [5.0, 5.0, 6.0])
    assert list(s["seeds"]) == [3, 3, 2]  # seed 3's robot is gone at the third step
    none = {k: _dash_traces(True).assign(seed=k) for k in (1, 2, 3)}
    abl = {k: _dash_traces(False).assign(seed=k) for k in (2, 3)}  # seed 1 has no ablation
    assert R.plot_no_torque(none, abl, tmp_path / "fig6.png")
    assert (tmp_path / "fig6.png").read_bytes()[:8] == PNG
    assert not R.plot_no_torque(none, {}, tmp_path / "none.png") and not (tmp_path / "none.png").exists()
    assert R.plot_torque_contacts(none[1], tmp_path / "fig5.png", by_seed=none)  # with every seed's panel
    assert (tmp_path / "fig5.png").read_bytes()[:8] == PNG


def test_a_seed_still_training_gets_its_own_curve_beside_its_cells_finished_seeds(tmp_path):
    root = tmp_path / "runs"
    _write_training(root / "velocity_flat_proposed" / "seed1", 0.2, 0.3, seed=1)
    _write_training(root / "velocity_flat_proposed" / "seed2", 0.6, 0.3, seed=2)
    (root / "velocity_flat_proposed" / "seed2" / "summary.json").unlink()  # seed 2 still training
    curves = R.weight_curves(R.load_weights(root), R.W_POS)
    done, partial = curves[("velocity", "flat", "proposed")], curves[("velocity", "flat", "proposed", 2)]
    assert (done["seeds"] == 1).all() and done["finished"].all()
    np.testing.assert_allclose(done["mean"], 0.2)  # seed 2 does not enter the finished mean
    assert not partial["finished"].iloc[0]
    np.testing.assert_allclose(partial["mean"], 0.6)


def test_cells_beyond_the_papers_tables_get_their_own_table_and_readme_section(runs, tmp_path):
    for seed, ret in ((1, 41.0), (2, 45.0)):
        _write_eval(runs / "velocity_flat_joint_pd" / f"seed{seed}", "none", _metrics(mean_return=ret, fall_rate=0.1))
    extra = R.tables.make_extra_table(R.load_metrics(runs))
    assert list(extra.index) == ["velocity / flat / joint_pd"]  # the paper's cells stay in Tables III-IV
    r = extra.loc["velocity / flat / joint_pd"]
    assert r["c_return"] == pytest.approx(43.0) and r["c_seeds"] == 2 and r["c_fall_rate"] == pytest.approx(0.1)
    # two seeds 41 and 45: s = 2.828, half-width 12.706 * 2.828 / sqrt(2) = 25.41
    assert r["c_return_ci95"] == pytest.approx(25.412, abs=1e-3)
    out = tmp_path / "out"
    R.build(runs, out)
    assert (out / "table_extra.csv").exists()
    assert "| velocity / flat / joint_pd | 43.00 ± 25.41 |" in (out / "README.md").read_text()


def test_disagreements_list_the_ratios_and_the_claims_whose_means_point_elsewhere_not_absolute_returns():
    from experiments.report.readme import disagreements
    t3 = pd.DataFrame({"proposed_return": [57.4], "proposed_return_paper": [55.53], "hybrid_return": [56.5],
                       "hybrid_return_paper": [39.58], "mpc_return": ["not run"], "mpc_return_paper": [64.36],
                       "proposed_over_mpc": ["not run"], "proposed_over_mpc_paper": [0.863],
                       "hybrid_over_proposed": [0.983], "hybrid_over_proposed_paper": [0.713]}, index=["flat"])
    t4 = pd.DataFrame({"proposed_over_hybrid": ["not run"], "proposed_over_hybrid_paper": [2.269]}, index=["flat"])
    claims = [("1", "MPC is best", "unclear (an interval straddles no effect; the means partly agree with the "
                                   "paper (1 of 4 comparisons))"),
              ("2", "proposed beats hybrid", "unclear (one seed: no interval; the means agree with the paper)"),
              ("3", "w_tau", "not supported")]
    out = disagreements(t3, t4, claims)
    assert out == ["Table III flat hybrid/proposed: 0.983 vs the paper's 0.713",
                   "claim (1) \"MPC is best\": " + claims[0][2],
                   "claim (3) \"w_tau\" is not supported by our runs"]


def test_training_wall_time_falls_back_to_the_one_session_of_an_old_summary():
    from experiments.report.runs import wall_s
    s = pd.DataFrame({"wall_s_total": [3600.0, float("nan")], "wall_s_this_session": [1800.0, 1200.0]})
    assert wall_s(s).tolist() == [3600.0, 1200.0]
    assert wall_s(pd.DataFrame({"wall_s_this_session": [5.0]})).tolist() == [5.0]


def test_the_tables_figure_is_skipped_without_evaluations(tmp_path):
    from experiments.report import figures as F
    assert F.plot_tables(pd.DataFrame(), pd.DataFrame(), pd.DataFrame(), tmp_path / "t.png") is False
    assert not (tmp_path / "t.png").exists()


def test_machine_time_counts_a_one_worker_run_half_and_commits_cover_every_session():
    from experiments.report.readme import machine_hours, run_commits
    s = pd.DataFrame([
        {"wall_s_total": 7200.0, "speed": {"num_workers": 1}, "commit": "c3", "commits_all_sessions": ["c1", "c2", "c3"]},
        {"wall_s_total": 3600.0, "speed": {"num_workers": 2}, "commit": "c4"},   # predates commits_all_sessions
    ])
    assert machine_hours(s) == pytest.approx(7200 / 2 / 3600 + 1.0)  # 2 h beside another run + 1 h alone
    assert run_commits(s, pd.DataFrame({"commit": ["e1", "c1"]})) == ["c1", "c2", "c3", "c4", "e1"]


def test_runs_md_names_every_session_commit_of_a_resumed_training():
    from experiments.report.readme import runs_markdown
    base = {"task": "velocity", "terrain": "flat", "controller": "proposed", "scale": "paper", "num_envs": 256,
            "iterations": 2000, "wall_s_total": 10.0, "final_mean_reward": 1.0, "command": "python -m a1_softmix.train"}
    s = pd.DataFrame([{**base, "seed": 1, "commit": "bbb", "commits_all_sessions": ["aaa", "bbb"]},
                      {**base, "seed": 2, "commit": "ccc"}])   # predates commits_all_sessions
    rows = [ln for ln in runs_markdown(s, pd.DataFrame()).splitlines() if ln.startswith("| velocity")]
    assert "| aaa, bbb |" in rows[0] and "| ccc |" in rows[1]


def test_the_readme_links_each_seed_1_policy_and_gif_and_says_when_joints_sit_at_their_clamp(runs, tmp_path):
    out = tmp_path / "results"
    (out / "gifs").mkdir(parents=True)
    (out / "gifs" / "velocity_flat_proposed.gif").write_bytes(b"GIF89a")
    (out / "runs" / "velocity_flat_proposed" / "seed1").mkdir(parents=True)
    (out / "runs" / "velocity_flat_proposed" / "seed1" / "policy.pt").write_bytes(b"x")
    (out / "runs" / "dash_flat_proposed" / "seed1").mkdir(parents=True)
    (out / "runs" / "dash_flat_proposed" / "seed1" / "policy.pt").write_bytes(b"x")
    readme = (R.build(runs, out), (out / "README.md").read_text())[1]
    media = readme.split("## Policies and GIFs")[1].split("## ")[0]
    assert ("| velocity / flat / proposed | [policy.pt](runs/velocity_flat_proposed/seed1/policy.pt) |"
            " ![velocity_flat_proposed](gifs/velocity_flat_proposed.gif) |") in media
    assert "| dash / flat / proposed | [policy.pt](runs/dash_flat_proposed/seed1/policy.pt) | — |" in media
    assert "at its limit" not in readme  # the fixture's evaluations have no joint-speed figures
    from experiments.report.readme import sanity_markdown
    m = pd.DataFrame({"task": "dash", "terrain": "flat", "controller": "proposed", "seed": [1, 2], "tag": "none",
                      "has_sanity": True, "sanity_broken": [[], []], "joint_speed_ratio_p99": [1.0, 0.7]})
    assert "In 1 of 2 evaluations with the figure the fastest joint's p99 speed is at its limit" in sanity_markdown(m)


def test_an_old_evaluation_is_flagged_for_a_bound_added_after_it_was_made():
    """Recorded at evaluation: only the speed broke a bound; its off-curve share 0.27 breaks
    the motor bound (≤ 0.05) added later, and both are named, in BOUNDS order."""
    from experiments.report.runs import sanity_of

    old = {"real_speed_m_s": 5.97, "motor_work_off_curve_share": 0.27, "joint_speed_p99_rad_s": 21.0,
           "sanity_violations": ["real_speed_m_s"]}
    assert sanity_of(old) == (True, ["real_speed_m_s", "motor_work_off_curve_share"])
    assert sanity_of({"real_speed_m_s": 1.0, "sanity_violations": []}) == (True, [])
    assert sanity_of({"mean_return": 3.0}) == (False, [])


def test_the_answer_settings_figures_sit_beside_the_tables_figures_they_repeat(runs, tmp_path):
    from experiments import plan

    name = plan.SETTINGS["motor_physics"].run_name("velocity", "flat", "proposed")
    _write_training(runs / name / "seed1", 0.6, 0.1)
    out = tmp_path / "results"
    R.build(runs, out)
    lines = (out / "README.md").read_text().splitlines()
    w_tau = next(ln for ln in lines if "(fig4_w_tau.png)" in ln)
    assert w_tau == "![w_tau over training](fig4_w_tau.png) ![w_tau over training, motor_physics](fig4_w_tau_motor_physics.png)"
    assert (out / "fig4_w_tau_motor_physics.png").read_bytes()[:8] == PNG
    # no dash run of the setting: its fig5 is not made, so the tables' fig5 stands alone
    assert next(ln for ln in lines if "(fig5_dash_torque_weight_contacts.png)" in ln).endswith(
        "(fig5_dash_torque_weight_contacts.png)")
