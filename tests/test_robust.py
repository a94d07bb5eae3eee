"""Issue 32's cases: no silent wrong result and no lost work (each test names its case)."""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import torch

from a1_softmix import checkpoints, cli, rundir
from a1_softmix.errors import ConfigError, NonFiniteError
from tests.conftest import ROOT, exported_policy, make_cfg, run_module

TINY = ["scale=smoke", "controller=joint_pd", "env.num_envs=2", "env.num_workers=0", "train.num_steps_per_env=4",
        "eval.num_workers=0"]


def _one_error_line(r) -> str:
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), r.stderr[-3000:]
    return lines[0]


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory) -> Path:
    cwd = tmp_path_factory.mktemp("tiny")
    r = run_module("a1_softmix.train", "+task=velocity", *TINY, "train.max_iterations=2", cwd=cwd, timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    return cwd


def _dir(cwd: Path) -> Path:
    return cwd / "runs" / "smoke" / "velocity_flat_joint_pd" / "seed1"


def test_case1_a_refused_command_leaves_the_runs_recorded_config_byte_identical(tiny_run):
    d = _dir(tiny_run)
    before = {p: p.read_bytes() for p in (d / ".hydra").iterdir()}
    r = run_module("a1_softmix.train", "+task=velocity", *TINY, "train.max_iterations=3", "env.sim.decimation=4",
                   cwd=tiny_run, timeout=120)
    assert r.returncode == 2 and "env.sim.decimation=4" in _one_error_line(r)
    assert {p: p.read_bytes() for p in (d / ".hydra").iterdir()} == before
    assert not list(d.glob("*.log"))  # no Hydra job log written into the run either
    summary = json.loads((d / "summary.json").read_text())
    assert summary["nonfinite_resets"] == 0 and summary["nonfinite_actions"] == 0  # case 7: in summary.json


def test_case2_a_second_process_on_a_run_directory_is_refused_and_a_killed_one_leaves_no_lock(tmp_path):
    with rundir.lock(tmp_path):
        with pytest.raises(ConfigError, match=rf"in use by another process \(pid {os.getpid()}\)"):
            with rundir.lock(tmp_path):
                pass
    code = f"from a1_softmix import rundir; import time\nwith rundir.lock({str(tmp_path)!r}):\n print('held', flush=True); time.sleep(60)"
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True,
                         env=dict(os.environ, PYTHONPATH=str(ROOT)))
    assert p.stdout.readline().strip() == "held"
    with pytest.raises(ConfigError, match=f"pid {p.pid}"):
        with rundir.lock(tmp_path):
            pass
    p.send_signal(signal.SIGKILL)
    p.wait()
    with rundir.lock(tmp_path):  # the kernel dropped the dead holder's lock
        pass


def test_case3_non_finite_actions_are_counted_per_robot_and_stop_a_training():
    from a1_softmix.config import batch_spec
    from a1_softmix.envs.vecenv import A1VecEnv, count_nonfinite_actions

    counts = np.zeros(3, dtype=np.int64)
    a = np.zeros((3, 4))
    a[1, 2], a[2, 0] = np.nan, np.inf
    assert count_nonfinite_actions(a, counts) == 2 and counts.tolist() == [0, 1, 1]
    cfg = make_cfg("+task=velocity", *TINY)
    env = A1VecEnv(batch_spec(cfg, 2, 0), 0)
    try:
        with pytest.raises(NonFiniteError, match="non-finite actions for 1 of 2 robots at env step 1"):
            env.step(torch.tensor([[float("nan")] * env.num_actions, [0.0] * env.num_actions]))
        assert env.nonfinite_actions.tolist() == [1, 0]
    finally:
        env.close()


def test_case3_an_update_that_leaves_nan_parameters_stops_the_training_in_one_line():
    from a1_softmix.runner import Runner

    class Alg:
        def save(self):
            return {"actor_state_dict": {"mlp.0.weight": torch.tensor([1.0, float("nan")])}, "critic_state_dict": {}}

    r = Runner.__new__(Runner)
    r.alg, r.logger, r.last_done = Alg(), None, None
    with pytest.raises(NonFiniteError, match=r"iteration 4's update left non-finite numbers in actor_state_dict\.mlp"):
        r._keep_last_done(4)
    assert r.last_done is None  # nothing kept to be saved


def test_case3_an_all_nan_policy_is_named_in_its_evaluation(tmp_path):
    exported_policy(tmp_path / "nan.pt", float("nan"))
    r = run_module("a1_softmix.evaluate", "+task=velocity", *TINY, f"checkpoint={tmp_path / 'nan.pt'}",
                   "eval.num_envs=2", "eval.episode_s=0.1", "eval.traces=false", cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    m = json.loads(next(tmp_path.glob("runs/smoke/checkpoints/*/nan-*/eval/*/metrics.json")).read_text())
    assert m["nonfinite_actions"] == 2 * 5 and m["robots_with_nonfinite_actions"] == 2  # 2 robots x 5 steps
    assert "emitted non-finite actions on 10 robot-steps" in r.stdout


def _fake_run(d: Path, task="dash", extra="") -> Path:
    d.mkdir(parents=True)
    (d / "config.yaml").write_text(f"task: {{name: {task}}}\nterrain: {{name: flat}}\ncontroller: {{name: joint_pd}}\n"
                                   f"actuator: {{name: a1_motor}}\nenv: {{sim: {{dt: 0.0025, decimation: 8{extra}}}}}\n")
    return exported_policy(d / "policy.pt", 0.0, task)


@pytest.mark.parametrize("args,message", [
    (["+task=velocity"], "task=velocity: {ckpt} was trained with task=dash"),
    (["env.sim.dt=0.005"], "env.sim.dt=0.005: {ckpt} was trained with env.sim.dt=0.0025"),
    (["actuator=urdf"], "actuator=urdf: {ckpt} was trained with actuator=a1_motor"),
])
def test_case4_evaluating_a_checkpoint_on_another_task_or_physics_is_refused(tmp_path, args, message):
    ckpt = _fake_run(tmp_path / "other" / "seed1")
    r = run_module("a1_softmix.evaluate", *args, *TINY, f"checkpoint={ckpt}", cwd=tmp_path, timeout=120)
    assert r.returncode == 2 and message.format(ckpt=ckpt) in _one_error_line(r)
    assert not list(tmp_path.rglob("metrics.json"))


def test_case5_metrics_json_is_strict_json_with_a_reason_for_each_null():
    out = cli.strict_json({"mean_vx": float("nan"), "fall_rate": 0.5, "nested": {"x": float("inf")}})
    assert out["mean_vx"] is None and out["nested"]["x"] is None and out["fall_rate"] == 0.5
    assert set(out["null_reasons"]) == {"mean_vx", "nested.x"}
    json.loads(json.dumps(out, allow_nan=False))


@pytest.mark.parametrize("args,message", [
    (["+env.numenvs=3"], "+env.numenvs: no such key; did you mean env.num_envs?"),
    (["+env.sim.gravity=-9.8"], "+env.sim.gravity: no such key"),
    (["env.num_envs=100000000"], "env.num_envs=100000000: must be <= "),
    (["env.sim.dt=1e9"], "env.sim.dt=1000000000.0: must be in (0, 0.02] [s]"),
    (["train.algorithm.learning_rate=-1"], "train.algorithm.learning_rate=-1"),
    (["train.algorithm.num_mini_batches=0"], "train.algorithm.num_mini_batches=0: must be >= 1"),
    (["train.algorithm.gamma=5"], "train.algorithm.gamma=5"),
    (["train.actor.hidden_dims=[]"], "train.actor.hidden_dims=[]: give one or more layer sizes"),
    (["train.max_iterations=99999999999999999999"], "train.max_iterations=99999999999999999999: must be <= 10000000"),
    (["env.sim.engine=ode"], "env.sim.engine=ode: allowed values are pybullet, mujoco"),
    (["controller.members.ik.low=[0.1,0.2]"], "controller.members.ik.low: "),
])
def test_case6_every_key_and_number_is_checked_in_one_line(args, message):
    from a1_softmix.config import validate

    with pytest.raises(ConfigError) as e:
        cfg = cli.compose_checked("config", ["+task=velocity", *args])
        validate(cfg)
    assert message in str(e.value) and "\n" not in str(e.value), str(e.value)


def test_case8_a_full_disk_says_so_and_keeps_the_last_good_checkpoint(tmp_path, monkeypatch):
    checkpoints.write(tmp_path / "model_4.pt", {"iter": 4})
    good = (tmp_path / "model_4.pt").read_bytes()

    def full(obj, f, *a, **k):
        Path(f).write_bytes(b"PK half")
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(torch, "save", full)
    with pytest.raises(checkpoints.CheckpointError) as e:
        checkpoints.write(tmp_path / "model_5.pt", {"iter": 5})
    assert str(e.value) == (f"no space left on device: could not write {tmp_path / 'model_5.pt'}; "
                            f"the last good checkpoint model_4.pt is kept")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model_4.pt"]
    assert (tmp_path / "model_4.pt").read_bytes() == good


def _ckpt(it: int, w: float) -> dict:
    return {"iter": it, "infos": {}, "actor_state_dict": {"w": torch.tensor([w])}, "critic_state_dict": {},
            "optimizer_state_dict": {}}


def test_case9_resume_falls_back_past_damaged_checkpoints_and_says_which(tmp_path, capsys):
    from a1_softmix.train import resolve_resume

    checkpoints.write(tmp_path / "model_0.pt", _ckpt(0, 1.0))
    checkpoints.write(tmp_path / "model_1.pt", _ckpt(1, float("nan")))  # loads, then NaN inside
    (tmp_path / "model_2.pt").write_bytes(b"PK\x03\x04 truncated")
    path, saved, = resolve_resume(make_cfg("+task=velocity", "resume=auto"), tmp_path)
    assert path == tmp_path / "model_0.pt" and saved["iter"] == 0
    said = capsys.readouterr().out
    assert "skipped model_2.pt (is not a readable rsl-rl checkpoint" in said
    assert "model_1.pt (holds non-finite numbers (actor_state_dict w))" in said and "resuming from model_0.pt" in said
    (tmp_path / "model_0.pt").write_bytes(b"")
    with pytest.raises(ConfigError, match="resume=auto: no checkpoint in .* reads"):
        resolve_resume(make_cfg("+task=velocity", "resume=auto"), tmp_path)


def test_case10_a_dead_worker_ends_the_run_in_one_line_with_the_last_finished_iteration_saved(tmp_path):
    import psutil

    env = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1")
    p = subprocess.Popen([sys.executable, "-m", "a1_softmix.train", "+task=velocity", *TINY, "env.num_envs=4",
                          "env.num_workers=2", "train.max_iterations=500", "train.save_interval=1000"],
                         cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    log = _dir(tmp_path) / "training.csv"
    deadline = time.time() + 180
    while time.time() < deadline and not (log.exists() and len(log.read_text().splitlines()) >= 3):
        time.sleep(0.2)
    trainer = psutil.Process(p.pid)
    worker = next(c for c in trainer.children() if c.cmdline() == trainer.cmdline())  # a forked worker
    worker.kill()
    try:
        out, err = p.communicate(timeout=120)
    finally:
        p.kill()
    assert p.returncode == 1, err[-2000:]
    assert "Traceback" not in err, err[-3000:]
    errors = [ln for ln in err.replace("\r", "\n").splitlines() if ln.startswith("error:")]
    assert len(errors) == 1, err[-3000:]  # the one line, beside the progress bar's redraws
    line = errors[0]
    assert f"(pid {worker.pid})" in line and "saved model_" in line and "rerun the same command to resume" in line
    saved = _dir(tmp_path) / line.split("saved ")[1].split(" ")[0]
    assert checkpoints.read(saved)["iter"] >= 1


def test_a_run_never_resumes_under_another_engine_and_records_without_one_mean_pybullet():
    from a1_softmix.train import check_setup

    now = {"train": "isaacgymenvs", "actuator": "a1_motor", "env.sim.dt": 0.0025, "env.sim.decimation": 8,
           "env.sim.cone_friction": False}
    check_setup({"setup": now}, {**now, "env.sim.engine": "pybullet"}, "model_3.pt", "")
    with pytest.raises(ConfigError, match="env.sim.engine=mujoco: model_3.pt was trained with env.sim.engine=pybullet"):
        check_setup({"setup": now}, {**now, "env.sim.engine": "mujoco"}, "model_3.pt", "")
