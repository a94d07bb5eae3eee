"""Entry points end to end at smoke scale: train, resume, evaluate, and bad input."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from tests.conftest import run_module

SMOKE = ["scale=smoke", "env.num_workers=1", "eval.num_workers=1"]


@pytest.fixture(scope="module")
def trained(tmp_path_factory) -> Path:
    """One smoke-scale training of the proposed mix, shared by the tests below."""
    cwd = tmp_path_factory.mktemp("train")
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, "train.max_iterations=2", cwd=cwd)
    assert r.returncode == 0, r.stderr[-2000:]
    return cwd


def _run_dir(cwd: Path, name="velocity_flat_proposed") -> Path:
    return cwd / "runs" / "smoke" / name / "seed1"


def test_train_writes_checkpoints_policy_weights_and_summary(trained):
    d = _run_dir(trained)
    assert (d / "model_0.pt").exists() and (d / "model_1.pt").exists()
    assert (d / "policy.pt").exists() and (d / "policy.onnx").exists()
    assert not [p.name for p in d.iterdir() if p.name.startswith("policy.onnx") and p.name != "policy.onnx"]  # one file
    from a1_softmix import onnx_policy
    from a1_softmix.observations import OBS_DIM

    meta = onnx_policy.metadata(d / "policy.onnx")
    assert meta["obs_dim"] == OBS_DIM == sum(n for _, n in meta["observation"])
    assert meta["action_dim"] == 38 and [k for k, _ in meta["action"]] == [
        "joint_position", "ik", "torque", "logits/joint_position", "logits/torque"]
    assert (d / ".hydra" / "config.yaml").exists()
    assert list(d.glob("events.out.tfevents*"))
    import pandas as pd

    log = pd.read_csv(d / "training.csv")
    assert list(log.iteration) == [0, 1]
    assert ((log.action_std - 1.0).abs() < 0.1).all() and (log.learning_rate > 0).all()
    assert (log.collect_s > 0).all() and (log.loss_bounds >= 0).all()
    header = (d / "weights.csv").read_text().splitlines()[0]
    assert header == "env_step,joint_position,ik,torque,pd"
    summary = json.loads((d / "summary.json").read_text())
    assert summary["iterations"] == 2 and summary["scale"] == "smoke"
    assert abs(summary["final_action_std"] - 1.0) < 0.1  # train.actor.init_std (isaacgymenvs), two updates later
    speed = summary["speed"]  # every run records its own speed
    assert speed["iterations_timed"] == 2 and speed["num_workers"] == 1 and speed["torch_threads"] >= 1
    for k in ("s_per_it", "s_per_it_last100", "collect_s_per_it", "learn_s_per_it", "substeps_per_s"):
        assert math.isfinite(speed[k]) and speed[k] > 0, (k, speed)
    assert abs(speed["s_per_it"] - speed["collect_s_per_it"] - speed["learn_s_per_it"]) < 1e-3
    # the per-iteration timers against the session's own wall clock (which adds start-up and saving)
    assert 2 * speed["s_per_it"] <= summary["wall_s_this_session"], (speed, summary["wall_s_this_session"])
    rows = pd.read_csv(d / "training.csv")  # written per iteration, apart from the summary
    assert speed["collect_s_per_it"] == pytest.approx(rows.collect_s.mean(), rel=1e-3)
    assert speed["learn_s_per_it"] == pytest.approx(rows.learn_s.mean(), rel=1e-3)
    assert len(speed["loadavg_at_start"]) == 3 and all(math.isfinite(x) and x >= 0 for x in speed["loadavg_at_start"])


def test_action_std_reads_a_scalar_or_a_log_std():
    import torch

    from a1_softmix.train import action_std

    assert action_std({"mlp.0.weight": torch.zeros(2), "distribution.std_param": torch.tensor([0.5, 1.5])}) == 1.0
    assert action_std({"distribution.log_std_param": torch.log(torch.tensor([2.0, 2.0]))}) == 2.0
    assert action_std({"mlp.0.weight": torch.zeros(2)}) is None


def test_rerunning_a_finished_run_does_not_train_again(trained):
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, "train.max_iterations=2", cwd=trained)
    assert r.returncode == 0
    assert "already trained" in r.stdout


def test_a_run_restored_without_checkpoints_counts_as_finished_and_is_never_overwritten(trained, tmp_path):
    """experiments.restore brings back a collected run: its policy and summary.json, no model_<it>.pt."""
    import shutil

    cwd = tmp_path / "copy"
    shutil.copytree(trained, cwd)
    d = _run_dir(cwd)
    for f in d.glob("model_*.pt"):
        f.unlink()
    n = json.loads((d / "summary.json").read_text())["iterations"]
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, f"train.max_iterations={n}", cwd=cwd)
    assert r.returncode == 0 and "already trained" in r.stdout, r.stderr[-2000:]
    assert not list(d.glob("model_*.pt"))
    policy = (d / "policy.pt").read_bytes()
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, f"train.max_iterations={n + 1}", cwd=cwd)
    assert r.returncode != 0 and "no model_<it>.pt to continue it from" in r.stderr.strip().splitlines()[-1]
    assert (d / "policy.pt").read_bytes() == policy and not list(d.glob("model_*.pt"))


def test_a_final_checkpoint_without_its_summary_is_exported_not_trained_again(trained, tmp_path):
    """A run killed between its last save and its summary: the rerun exports and summarises."""
    import shutil

    cwd = tmp_path / "copy"
    shutil.copytree(trained, cwd)
    d = _run_dir(cwd)
    rows = (d / "training.csv").read_text()
    (d / "summary.json").unlink()
    (d / "policy.pt").unlink()
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, "train.max_iterations=2", cwd=cwd)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "model_1.pt is the last iteration: exporting it" in r.stdout
    assert (d / "policy.pt").exists() and not (d / "model_2.pt").exists()
    assert (d / "training.csv").read_text() == rows  # no row dropped, none added
    summary = json.loads((d / "summary.json").read_text())
    import pandas as pd

    assert summary["iterations"] == 2
    assert summary["final_mean_reward"] == pytest.approx(pd.read_csv(d / "training.csv").mean_reward.iloc[-1], abs=1e-3)


def test_longer_run_resumes_from_the_last_checkpoint(trained):
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, "train.max_iterations=3", cwd=trained)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "resumed from" in r.stdout and "model_1.pt at iteration 2" in r.stdout
    iterations = [int(line.split(",")[0]) for line in (_run_dir(trained) / "training.csv").read_text().splitlines()[1:]]
    assert iterations == [0, 1, 2]  # one row per iteration across the resume
    assert (_run_dir(trained) / "model_2.pt").exists()
    summary = json.loads((_run_dir(trained) / "summary.json").read_text())
    assert len(summary["commits_all_sessions"]) == 2  # the first session's and this one's
    assert summary["session_start_iterations"] == [0, 2]  # where each session's random streams began
    assert summary["wall_s_total"] > summary["wall_s_this_session"] > 0


def test_a_resume_redoes_the_iteration_after_its_checkpoint_and_drops_that_iterations_rows(trained, tmp_path):
    """Interrupted after later iterations logged but before their checkpoints were written:
    resuming from model_0.pt redoes iteration 1, so the later rows go and every row appears once."""
    import shutil

    import pandas as pd

    cwd = tmp_path / "copy"
    shutil.copytree(trained, cwd)
    d = _run_dir(cwd)
    for f in [*d.glob("model_*.pt"), d / "summary.json", d / "policy.pt"]:  # tests before may have trained on
        if f.name != "model_0.pt":
            f.unlink()
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, "train.max_iterations=2", cwd=cwd)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "model_0.pt at iteration 1" in r.stdout
    assert pd.read_csv(d / "training.csv").iteration.tolist() == [0, 1]
    steps = pd.read_csv(d / "weights.csv").env_step.tolist()
    per_it = 16  # train.num_steps_per_env at scale=smoke, with a row every 4 env steps
    assert steps == list(range(4, 2 * per_it + 1, 4)), steps



def test_a_resume_under_another_reward_is_refused_in_one_line_naming_the_key(trained, tmp_path):
    import shutil

    cwd = tmp_path / "copy"
    shutil.copytree(trained, cwd)
    d = _run_dir(cwd)
    for f in [d / "summary.json", d / "policy.pt"]:
        f.unlink(missing_ok=True)
    before = sorted(p.name for p in d.iterdir())
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, "train.max_iterations=3",
                   "task.rewards.torque_sq.weight=-1e-4", cwd=cwd)
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: task.rewards.torque_sq.weight=-0.0001: ") and \
        "was trained with task.rewards.torque_sq.weight=-2.5e-05" in lines[0], r.stderr
    assert sorted(p.name for p in d.iterdir()) == before  # nothing written


def test_what_a_resume_may_change_is_only_how_fast_and_how_often_it_runs():
    from omegaconf import OmegaConf

    from a1_softmix.config import compose_config
    from a1_softmix.rundir import learning_change

    base = compose_config(["+task=velocity", "scale=smoke"], "config")
    faster = compose_config(["+task=velocity", "scale=smoke", "env.num_workers=2", "train.torch_threads=1",
                             "train.max_iterations=4000", "train.save_interval=10"], "config")
    assert learning_change(base, faster) is None
    assert learning_change(base, compose_config(["+task=velocity", "scale=smoke", "controller.pd.kp=40"], "config")) \
        == ("controller.pd.kp", 55.0, 40.0)
    assert learning_change(base, compose_config(["+task=velocity", "scale=smoke", "terrain=uneven"], "config"))[0] \
        .startswith("terrain.")
    older = OmegaConf.create(OmegaConf.to_container(base))
    del older.terrain["friction"]  # a key added to the code since: not compared
    assert learning_change(older, base) is None

def test_evaluate_writes_the_protocol_metrics(trained):
    r = run_module("a1_softmix.evaluate", "+task=velocity", *SMOKE, "train.max_iterations=3", cwd=trained)
    assert r.returncode == 0, r.stderr[-2000:]
    d = _run_dir(trained) / "eval" / "none"
    m = json.loads((d / "metrics.json").read_text())
    for key in ("mean_return", "return_std", "fall_rate", "vx_rmse", "vy_rmse", "wz_rmse", "mean_vx",
                "mean_air_time", "num_episodes"):
        assert key in m
    assert m["num_episodes"] == 8
    # the tracking terms' weights (2 + 1) are the most reward per second of episode
    assert 0.0 <= m["mean_return"] <= 3.0 * m["episode_s"] + 1e-6
    assert len((d / "episodes.csv").read_text().splitlines()) == 9
    assert "w_torque" in (d / "traces.csv").read_text().splitlines()[0]
    import pandas as pd

    ep = pd.read_csv(d / "episodes.csv")  # the per-robot file the metrics summarise
    assert m["mean_return"] == pytest.approx(ep["return"].mean(), rel=1e-5)
    assert m["fall_rate"] == pytest.approx(ep.fell.mean())
    # over every valid step: the robots' means weighted by their episode lengths
    assert m["mean_vx"] == pytest.approx((ep.mean_vx * ep.length_s).sum() / ep.length_s.sum(), rel=1e-4, abs=1e-6)


def test_evaluating_a_standing_robot_scores_the_hand_computed_return_of_a_missed_command(tmp_path, standing_policy):
    """Action 0 under joint-PD holds the middle of each joint's range: the robot stands. At the
    command (0.5, 0, 0) it misses vx by 0.5 m/s and wz by nothing, so each second earns
    2·exp(-0.5²/0.4) + 1·exp(0) (conf/task/velocity.yaml; the torque and z terms are ~1e-3)."""
    r = run_module("a1_softmix.evaluate", "+task=velocity", "controller=joint_pd", *SMOKE, f"checkpoint={standing_policy}",
                   "eval.command=[0.5,0.0,0.0]", "eval.episode_s=2.0", "eval.traces=false", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    # a policy file with no training config beside it evaluates into a folder of its own
    m = json.loads(next(tmp_path.glob("runs/smoke/checkpoints/velocity_flat_joint_pd/stand-*/eval/*/metrics.json")).read_text())
    assert not (tmp_path / "runs/smoke/velocity_flat_joint_pd").exists()
    assert m["fall_rate"] == 0.0 and abs(m["mean_vx"]) < 0.05
    assert m["vx_rmse"] == pytest.approx(0.5, abs=0.05)
    assert m["mean_return"] == pytest.approx(2.0 * (2.0 * np.exp(-0.25 / 0.4) + 1.0), rel=0.05)  # 4.14


def test_evaluate_skips_what_it_has_done_and_redoes_it_when_the_policy_file_changes(trained, tmp_path):
    import shutil

    ckpt = tmp_path / "ckpt.pt"
    shutil.copy2(_run_dir(trained) / "model_0.pt", ckpt)
    args = ("+task=velocity", *SMOKE, f"checkpoint={ckpt}", "eval.command=[0.5,0.0,0.0]", "eval.episode_s=0.4",
            "eval.traces=false")
    runs = [None] * 3
    for i in range(3):
        if i == 2:
            shutil.copy2(_run_dir(trained) / "model_1.pt", ckpt)  # retrained: same path, other weights
        runs[i] = run_module("a1_softmix.evaluate", *args, cwd=trained)
        assert runs[i].returncode == 0, runs[i].stderr[-2000:]
    said = ["already evaluated" in r.stdout for r in runs]
    assert said == [False, True, False]


def test_evaluate_with_a_fixed_command_and_the_no_torque_ablation(trained):
    r = run_module("a1_softmix.evaluate", "+task=velocity", *SMOKE, "ablation=no_torque",
                   "eval.command=[1.0,0.0,0.0]", "eval.traces=false", cwd=trained)
    assert r.returncode == 0, r.stderr[-2000:]
    d = _run_dir(trained) / "eval" / "no_torque_cmd1_0_0"
    m = json.loads((d / "metrics.json").read_text())
    assert m["mean_w_torque"] == 0.0 and m["mean_w_pd"] == 1.0
    import pandas as pd

    ep = pd.read_csv(d / "episodes.csv")
    assert (ep.cmd_vx == 1.0).all() and (ep.cmd_wz == 0.0).all()


def test_training_the_mpc_says_it_is_evaluated_not_trained(tmp_path):
    r = run_module("a1_softmix.train", "+task=velocity", "controller=mpc", *SMOKE, cwd=tmp_path)
    assert r.returncode == 0
    assert r.stdout.strip().splitlines()[-1].startswith("controller=mpc is evaluated, not trained")


# Each of these ends in one line naming the key and what is allowed.
BAD = [
    ([], "task: no task given; add +task=dash or +task=velocity"),
    (["+task=run"], "task=run: unknown task; allowed: dash, velocity"),
    (["+task=velocity", "terrain=hilly"], "terrain=hilly: unknown terrain; allowed: flat, uneven"),
    (["+task=velocity", "controller=pid"], "controller=pid: unknown controller; allowed:"),
    (["+task=velocity", "scale=huge"], "scale=huge: unknown scale; allowed: paper, smoke"),
    (["+task=velocity", "env.num_envs=0"], "env.num_envs=0: must be >= 1"),
    (["+task=velocity", "env.num_envs=2", "env.num_workers=3"], "env.num_workers=3: must be <= env.num_envs (2)"),
    (["+task=velocity", "eval.num_workers=-1"], "eval.num_workers=-1: must be >= 0"),
    (["+task=velocity", "env.sim.dt=-0.01"], "env.sim.dt=-0.01: must be > 0"),
    (["+task=velocity", "train.torch_threads=0"], "train.torch_threads=0: must be >= 1"),
    (["+task=velocity", "seed=-1"], "seed=-1: must be in [0, 2**32)"),
    (["+task=dash", "task.episode_s=0"], "task.episode_s=0.0: must be > 0"),
    (["+task=velocity", "env.sim.decimation=0"], "env.sim.decimation=0: must be >= 1"),
    (["+task=velocity", "controller.pd.kp=-5"], "controller.pd: gains must be finite and >= 0"),
    (["+task=velocity", "controller.granularity=foot"],
     "controller.granularity='foot' is not allowed; allowed: robot, leg, joint"),
    (["+task=velocity", "ablation=no_ik"], "ablation='no_ik' is not allowed; allowed: none, no_torque"),
    (["+task=velocity", "train.weights_every_steps=0"], "train.weights_every_steps=0: must be >= 1"),
    (["+task=velocity", "env.worker_timeout_s=0"], "env.worker_timeout_s=0.0: must be > 0"),
    (["+task=velocity", "terrain.friction=0"], "terrain.friction=0.0, terrain.restitution=0.0: friction must be > 0"),
    (["+task=velocity", "eval.command=[0.5,0,nan]"], "eval.command=[0.5, 0, nan]: give [vx, vy, wz], finite"),
    (["+task=velocity", "+controller.members.ik.low=[0,0.2]"], "controller.members.ik.low=[0.0, 0.2]: give 3 finite numbers"),
    (["+task=velocity", "resume=true"], "resume=true: no model_<it>.pt to resume in"),
    (["+task=velocity", "resume=/nope/model_3.pt"], "resume=/nope/model_3.pt: no such checkpoint file"),
]


def _train_checks(args: list[str], run_dir: Path) -> None:
    """What train.main does before any work, in-process."""
    from a1_softmix import cli
    from a1_softmix.config import validate
    from a1_softmix.train import checkpoint_to_resume
    from tests.conftest import make_cfg

    cli.check_argv(args)
    cfg = make_cfg(*args)
    validate(cfg)
    checkpoint_to_resume(cfg, run_dir)


@pytest.mark.parametrize("args,message", BAD, ids=[m.split(":")[0] for _, m in BAD])
def test_bad_training_input_is_rejected_naming_the_key(tmp_path, args, message):
    from a1_softmix.errors import ConfigError

    with pytest.raises(ConfigError) as e:
        _train_checks(args, tmp_path)
    assert message in str(e.value) and "\n" not in str(e.value)


def _bad(key: str) -> tuple[list[str], str]:
    return next(b for b in BAD if b[1].startswith(key))


# Through the real command line: an argv check, a group, a value and the resume check.
@pytest.mark.parametrize("key", ["task:", "terrain=", "env.num_envs=", "resume=true"])
def test_bad_training_input_ends_in_one_stderr_line_before_any_work(tmp_path, key):
    args, message = _bad(key)
    r = run_module("a1_softmix.train", *args, "scale=smoke", cwd=tmp_path, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and message in lines[0], r.stderr
    assert not list(tmp_path.rglob("model_*.pt")) and not (tmp_path / "results").exists()


def test_evaluate_with_a_missing_or_broken_checkpoint_fails_in_one_line(tmp_path):
    broken = tmp_path / "broken.pt"
    broken.write_bytes(b"not a checkpoint")
    for ckpt, msg in ((tmp_path / "none.pt", "no such file"), (broken, "not an ONNX, TorchScript policy or rsl-rl")):
        r = run_module("a1_softmix.evaluate", "+task=velocity", "scale=smoke", f"checkpoint={ckpt}",
                       cwd=tmp_path, timeout=60)
        assert r.returncode == 2
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and f"checkpoint={ckpt}" in lines[0] and msg in lines[0], r.stderr


@pytest.mark.parametrize("first", ["SIGINT", "SIGTERM"])
def test_ctrl_c_saves_a_whole_checkpoint_despite_a_second_signal_and_leaves_no_worker_behind(tmp_path, first):
    """Signals go to the whole process group, as Ctrl-C and `timeout` send them; the user sees
    the one "interrupted: saved" line, and no worker's traceback."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import psutil

    from tests.conftest import ROOT

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "a1_softmix.train", "+task=velocity", "controller=joint_pd",
                          *SMOKE, "env.num_workers=2", "train.max_iterations=500", "train.save_interval=1000"],
                         cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)  # its own process group: the workers get the signals too
    run = _run_dir(tmp_path, "velocity_flat_joint_pd")
    deadline = time.time() + 240
    while not (run / "model_0.pt").exists() and time.time() < deadline:  # the first save: iteration 0
        time.sleep(0.5)
    trainer = psutil.Process(p.pid)
    children = trainer.children(recursive=True)
    assert len([c for c in children if c.cmdline() == trainer.cmdline()]) == 2  # the two forked workers
    time.sleep(2)
    os.killpg(p.pid, getattr(signal, first))
    time.sleep(0.05)
    os.killpg(p.pid, signal.SIGTERM)  # a second signal, as `timeout` sends to the group: ignored
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err[-2000:]
    assert "interrupted: saved" in out
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-2000:]
    saved = Path(out.split("interrupted: saved ")[1].split(";")[0])
    assert saved.parent == run and saved.exists()
    import torch

    assert torch.load(saved, weights_only=True)["iter"] == int(saved.stem.split("_")[1])  # whole, not cut short
    assert not list(run.glob("*.tmp"))
    time.sleep(0.5)
    assert [c.pid for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE] == []



@pytest.mark.parametrize("to", ["launcher", pytest.param("group", marks=pytest.mark.slow)])  # the group: make test-slow
def test_ctrl_c_on_a_sweep_of_two_trainings_side_by_side_saves_both_and_exits_130(tmp_path, to):
    """`make reproduce` trains two at a time through Hydra's joblib launcher: an interrupt must
    reach both jobs and the launcher must wait while each saves (joblib kills its workers on a
    KeyboardInterrupt or a job's sys.exit)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    import psutil
    import torch

    from tests.conftest import ROOT

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "a1_softmix.train", "-m", "hydra/launcher=joblib",
                          "hydra.launcher.n_jobs=2", "+task=velocity", "controller=joint_pd,hybrid", *SMOKE,
                          "train.max_iterations=500", "train.save_interval=1000", "train.torch_threads=1"],
                         cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    runs = [_run_dir(tmp_path, f"velocity_flat_{c}") for c in ("joint_pd", "hybrid")]
    deadline = time.time() + 300
    while not all((r / "model_0.pt").exists() for r in runs) and time.time() < deadline and p.poll() is None:
        time.sleep(0.5)
    assert p.poll() is None, p.communicate()[1][-2000:]
    children = psutil.Process(p.pid).children(recursive=True)

    def iterations(r: Path) -> int:  # training.csv: a header, then a row per finished iteration
        f = r / "training.csv"
        return len(f.read_text().splitlines()) - 1 if f.exists() else 0

    while min(map(iterations, runs)) < 3 and time.time() < deadline and p.poll() is None:
        time.sleep(0.5)  # a few iterations past model_0.pt, however loaded the machine
    assert min(map(iterations, runs)) >= 3, "a training did not reach 3 iterations in 300 s"
    if to == "launcher":  # the launcher alone (kill -INT): it passes the interrupt on to its jobs
        os.kill(p.pid, signal.SIGINT)
    else:  # Ctrl-C: every process of the group, then the launcher's copy reaches the jobs again
        os.killpg(p.pid, signal.SIGINT)
    out, err = p.communicate(timeout=120)
    assert p.returncode == 130, err[-2000:]
    assert out.count("interrupted: saved") == 2, out[-2000:]
    for r in runs:
        saved = max(r.glob("model_*.pt"), key=lambda f: int(f.stem.split("_")[1]))
        assert int(saved.stem.split("_")[1]) > 0
        assert torch.load(saved, weights_only=True)["iter"] == int(saved.stem.split("_")[1])
    time.sleep(0.5)
    assert [c.pid for c in children if c.is_running() and c.status() != psutil.STATUS_ZOMBIE] == []


def test_ctrl_c_on_a_sweep_run_one_after_the_other_saves_and_ends_the_sweep(tmp_path):
    """Hydra's basic launcher runs its jobs in its own process: an interrupt saves the running
    training and ends the sweep there (the next job does not start)."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import ROOT

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "a1_softmix.train", "-m", "+task=velocity",
                          "controller=joint_pd,hybrid", *SMOKE, "train.max_iterations=500", "train.save_interval=1000"],
                         cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    first, second = (_run_dir(tmp_path, f"velocity_flat_{c}") for c in ("joint_pd", "hybrid"))
    deadline = time.time() + 240
    while not (first / "model_0.pt").exists() and time.time() < deadline and p.poll() is None:
        time.sleep(0.5)
    time.sleep(2)
    os.killpg(p.pid, signal.SIGINT)
    out, err = p.communicate(timeout=60)
    assert p.returncode == 130, err[-2000:]
    assert out.count("interrupted: saved") == 1 and not second.exists(), out[-2000:]

def test_training_csv_rebuilt_from_tensorboard_matches_the_one_the_trainer_wrote(trained, tmp_path):
    """Runs started before the trainer wrote training.csv get it from their event files."""
    import shutil

    import pandas as pd

    from a1_softmix.legacy_tensorboard import training_csv_from_tensorboard

    d = tmp_path / "run"
    shutil.copytree(_run_dir(trained), d)
    written = pd.read_csv(d / "training.csv")
    (d / "training.csv").unlink()
    rebuilt = pd.read_csv(training_csv_from_tensorboard(d))
    assert list(rebuilt.iteration) == list(written.iteration)
    for col in ("action_std", "mean_reward", "learning_rate", "loss_value"):
        pd.testing.assert_series_equal(rebuilt[col], written[col], rtol=1e-4, check_names=False)
