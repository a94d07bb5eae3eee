"""experiments.reproduce's collect step on hand-made run directories."""

from __future__ import annotations

import pandas as pd

from experiments import reproduce


def _touch(path, text="x"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)


def test_collect_copies_finished_runs_skips_training_ones_and_keeps_every_robot_of_dash_traces(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "results"
    done = runs / "dash_flat_proposed" / "seed1"
    for name in ("summary.json", "weights.csv", "policy.pt", "model_1999.pt", ".hydra/config.yaml",
                 "eval/none/metrics.json", "eval/none/episodes.csv"):
        _touch(done / name)
    pd.DataFrame({"robot": range(64), "step": 0, "w_torque": 0.5, "w_ik": 0.1, "w_torque@FR": 0.7}).to_csv(
        done / "eval/none/traces.csv", index=False)
    training = runs / "dash_flat_hybrid" / "seed1"
    for name in ("weights.csv", "model_650.pt"):
        _touch(training / name)
    _touch(runs / "velocity_flat_hybrid" / "seed2" / ".hydra/config.yaml")  # just started: no checkpoint yet
    later = runs / "velocity_uneven_hybrid" / "seed1"  # finished, sorted after the dash run
    for name in ("summary.json", "training.csv", "eval/none/metrics.json"):
        _touch(later / name)
    _touch(later / "policy.pt", "the weights")
    _touch(later / "eval/none/traces.csv", "robot,step,w_torque\n0,0,0.5\n")  # velocity traces stay in runs/
    mpc = runs / "velocity_flat_mpc" / "seed1"  # evaluated only: no summary, no checkpoints
    _touch(mpc / "eval/none/metrics.json")
    motor_mpc = runs / "velocity_flat_mpc_a1_dc_motor" / "seed1"  # the MPC under another physics
    _touch(motor_mpc / "eval/none/metrics.json")

    reproduce.collect(runs, out)

    got = out / "runs" / "dash_flat_proposed" / "seed1"
    assert sorted(p.relative_to(got).as_posix() for p in got.rglob("*") if p.is_file()) == [
        "config.yaml", "eval/none/episodes.csv", "eval/none/metrics.json", "eval/none/traces.csv.gz",
        "policy.pt", "summary.json", "weights.csv"]
    kept = pd.read_csv(got / "eval/none/traces.csv.gz")
    assert sorted(kept.robot) == list(range(64)) and list(kept.columns) == ["robot", "step", "w_torque", "w_torque@FR"]
    assert not (out / "runs" / "dash_flat_hybrid").exists() and not (out / "runs" / "velocity_flat_hybrid").exists()
    got = out / "runs" / "velocity_uneven_hybrid" / "seed1"
    assert sorted(p.relative_to(got).as_posix() for p in got.rglob("*") if p.is_file()) == [
        "eval/none/metrics.json", "policy.pt", "summary.json", "training.csv"]
    assert (got / "policy.pt").read_text() == "the weights"
    before = (out / "runs" / "dash_flat_proposed" / "seed1" / "eval/none/traces.csv.gz").read_bytes()
    reproduce.collect(runs, out)
    assert (out / "runs" / "dash_flat_proposed" / "seed1" / "eval/none/traces.csv.gz").read_bytes() == before
    assert (out / "runs" / "velocity_flat_mpc" / "seed1" / "eval/none/metrics.json").exists()
    assert (out / "runs" / "velocity_flat_mpc_a1_dc_motor" / "seed1" / "eval/none/metrics.json").exists()


def test_a_misspelt_or_unknown_argument_stops_before_any_stage(capsys):
    """`reproduce smoke` once fell through to the day-long paper scale."""
    for argv, bad in ((["smoke"], "smoke"), (["scale=smoke", "seeds=1"], "seeds=1"), (["scale=huge"], "scale=huge")):
        assert reproduce.main(argv) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith(f"error: {bad}") and "allowed" in err[0], err


def test_the_smoke_check_trains_evaluates_and_reports_under_scratch_smoke_apart_from_runs():
    out = reproduce.SMOKE_DIR / "results"
    plan = reproduce.stages("smoke", out)
    runs = str(reproduce.SMOKE_DIR / "runs" / "smoke")
    report = next(st for st in plan if st.argv[:2] == ["-m", "experiments.report"])
    assert report.argv[report.argv.index("--runs") + 1] == runs and "--scale" in report.argv
    assert next(st for st in plan if st.argv[0] == "collect").argv[1:] == [runs, str(out)]
    assert reproduce.work_dir("smoke") == reproduce.SMOKE_DIR and reproduce.work_dir("paper") == reproduce.ROOT
    assert not any(str(reproduce.ROOT / "runs") in " ".join(st.argv) for st in plan)
    # at smoke scale a stage costs its measured seconds: none at nothing, a few minutes in all
    # (the tables' stages, every other setting of plan.SETTINGS and the open questions)
    assert min(st.cost for st in plan) >= 1 and 2 * 60 < sum(st.cost for st in plan) < 30 * 60  # seconds


def test_an_interrupted_stage_is_waited_for_while_it_saves_then_the_pipeline_exits_130(tmp_path):
    """run_stage passes a SIGINT on to the stage's process and waits for it; subprocess.run would
    kill it 0.25 s later, before a training's checkpoint is written."""
    import os
    import signal
    import subprocess
    import sys
    import time

    from tests.conftest import ROOT

    saved = tmp_path / "saved"
    stage = ("import signal, sys, time, pathlib\n"
             "def save(*_):\n"
             f"    time.sleep(1.5); pathlib.Path({str(saved)!r}).write_text('checkpoint'); sys.exit(130)\n"
             "signal.signal(signal.SIGINT, save)\n"
             f"pathlib.Path({str(tmp_path / 'started')!r}).write_text('')\n"
             "time.sleep(60)\n")
    pipeline = (f"import sys; from pathlib import Path; from experiments.reproduce import run_stage\n"
                f"sys.exit(run_stage([sys.executable, '-c', {stage!r}], Path({str(tmp_path)!r})))\n")
    p = subprocess.Popen([sys.executable, "-c", pipeline], cwd=ROOT, env=dict(os.environ, PYTHONPATH=str(ROOT)))
    deadline = time.time() + 120  # a loaded machine takes long to import the pipeline
    while not (tmp_path / "started").exists() and time.time() < deadline:
        time.sleep(0.05)
    assert (tmp_path / "started").exists(), "the stage did not start in 120 s"
    os.kill(p.pid, signal.SIGINT)  # the pipeline alone, as `kill -INT` sends it
    assert p.wait(timeout=30) == 130
    assert saved.read_text() == "checkpoint"
