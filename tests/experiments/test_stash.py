"""experiments.stash: an unfinished run's last checkpoint is kept, at most every 30 minutes of
training; a finished run's stash goes."""

import os
import time

import pytest

from experiments.stash import EVERY_S, last_checkpoint, main, stash


def _run(root, name, iters, finished=False):
    run = root / name / "seed1"
    (run / ".hydra").mkdir(parents=True)
    old = time.time() - 60
    for it in iters:
        (run / f"model_{it}.pt").write_bytes(b"ckpt%d" % it)
        os.utime(run / f"model_{it}.pt", (old, old))
    (run / ".hydra" / "config.yaml").write_text("seed: 1\n")
    (run / "training.csv").write_text("iteration\n0\n")
    if finished:
        (run / "summary.json").write_text("{}")
    return run


def test_the_last_checkpoint_is_the_highest_iteration_not_the_longest_name(tmp_path):
    run = _run(tmp_path, "velocity_flat_hybrid", [50, 100, 1000, 999])
    (run / "model_best.pt").write_bytes(b"")  # not an iteration
    assert last_checkpoint(run).name == "model_1000.pt"


def test_a_checkpoint_still_being_written_is_passed_over_for_the_one_before(tmp_path):
    run = _run(tmp_path, "velocity_flat_hybrid", [50, 100])
    (run / "model_150.pt").write_bytes(b"half")  # just now
    assert last_checkpoint(run).name == "model_100.pt"


def test_stash_copies_unfinished_runs_and_removes_the_stash_of_finished_ones(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "in_progress"
    _run(runs, "velocity_uneven_hybrid", [800, 850])
    _run(runs, "velocity_flat_hybrid", [1999], finished=True)
    (out / "velocity_flat_hybrid" / "seed1").mkdir(parents=True)  # an earlier stash
    (out / "velocity_uneven_hybrid" / "seed1").mkdir(parents=True)
    (out / "velocity_uneven_hybrid" / "seed1" / "model_459.pt").write_bytes(b"old")
    old = time.time() - 61 - EVERY_S  # stashed over 30 min of training before model_850
    os.utime(out / "velocity_uneven_hybrid" / "seed1" / "model_459.pt", (old, old))
    lines = stash(runs, out)
    kept = out / "velocity_uneven_hybrid" / "seed1"
    assert sorted(p.name for p in kept.iterdir()) == ["RESUME.md", "config.yaml", "model_850.pt", "training.csv"]
    assert (kept / "model_850.pt").read_bytes() == b"ckpt850"
    assert not (out / "velocity_flat_hybrid" / "seed1").exists()
    assert lines == ["velocity_flat_hybrid/seed1: finished, stash removed", "velocity_uneven_hybrid/seed1: model_850.pt"]


def test_the_resume_note_names_the_iteration_the_commits_and_the_command(tmp_path):
    import torch

    runs, out = tmp_path / "runs", tmp_path / "in_progress"
    run = _run(runs, "velocity_uneven_hybrid", [800])
    (run / ".hydra" / "overrides.yaml").write_text("- +task=velocity\n- terrain=uneven\n- seed=1\n")
    torch.save({"iter": 820, "infos": {"commits": ["d9a285a2afa4", "24e20b191b52"]}}, run / "model_820.pt")
    os.utime(run / "model_820.pt", (time.time() - 60, time.time() - 60))
    stash(runs, out)
    note = (out / "velocity_uneven_hybrid" / "seed1" / "RESUME.md").read_text()
    assert note.startswith("# velocity_uneven_hybrid/seed1 at iteration 820")
    assert "commits d9a285a, 24e20b1" in note
    assert f"cp results/in_progress/velocity_uneven_hybrid/seed1/* {runs.as_posix()}/velocity_uneven_hybrid/seed1/" in note
    assert "python -m a1_softmix.train +task=velocity terrain=uneven seed=1" in note


def _age(path, seconds_ago):
    t = time.time() - seconds_ago
    os.utime(path, (t, t))


def test_a_checkpoint_under_30_minutes_of_training_after_the_stashed_one_leaves_the_stash_alone(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "in_progress"
    run = _run(runs, "dash_flat_hybrid", [100])
    _age(run / "model_100.pt", 60 + 29 * 60)
    assert stash(runs, out) == ["dash_flat_hybrid/seed1: model_100.pt"]
    assert stash(runs, out) == []  # the same checkpoint again: nothing to do
    (run / "model_150.pt").write_bytes(b"ckpt150")
    _age(run / "model_150.pt", 60)  # written 29 min of training after model_100
    lines = stash(runs, out)
    assert lines == ["dash_flat_hybrid/seed1: model_100.pt kept (model_150.pt is under 30 min of training later)"]
    assert sorted(p.name for p in (out / "dash_flat_hybrid" / "seed1").glob("*.pt")) == ["model_100.pt"]


def test_a_checkpoint_30_minutes_of_training_later_replaces_the_stash_which_holds_only_it(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "in_progress"
    run = _run(runs, "dash_flat_hybrid", [100])
    _age(run / "model_100.pt", 61 + EVERY_S)
    stash(runs, out)
    (run / "model_200.pt").write_bytes(b"ckpt200")
    _age(run / "model_200.pt", 60)  # 30 min of training after model_100
    assert stash(runs, out) == ["dash_flat_hybrid/seed1: model_200.pt"]
    assert sorted(p.name for p in (out / "dash_flat_hybrid" / "seed1").glob("*.pt")) == ["model_200.pt"]
    # every_s=0 stashes whatever is newest
    (run / "model_210.pt").write_bytes(b"ckpt210")
    _age(run / "model_210.pt", 30)
    assert stash(runs, out, every_s=0) == ["dash_flat_hybrid/seed1: model_210.pt"]


def test_a_negative_interval_is_refused_naming_the_option(tmp_path):
    (tmp_path / "runs").mkdir()
    with pytest.raises(SystemExit, match=r"--every-min=-1: must be >= 0"):
        main(["--runs", str(tmp_path / "runs"), "--every-min", "-1"])


def test_a_run_started_again_from_scratch_never_replaces_a_further_stash(tmp_path):
    # a fresh clone where the stash was not restored: the new run's early checkpoint is newer on
    # disk than the checked-out stash, but far behind it in training
    runs, out = tmp_path / "runs", tmp_path / "in_progress"
    run = _run(runs, "dash_flat_proposed", [1545])
    _age(run / "model_1545.pt", 61 + 2 * EVERY_S)
    stash(runs, out)
    (run / "model_1545.pt").unlink()
    (run / "model_50.pt").write_bytes(b"ckpt50")
    _age(run / "model_50.pt", 60)
    lines = stash(runs, out, every_s=0)
    assert len(lines) == 1 and "model_1545.pt kept: the run's model_50.pt is behind it" in lines[0]
    dst = out / "dash_flat_proposed" / "seed1"
    assert sorted(p.name for p in dst.glob("*.pt")) == ["model_1545.pt"]
    assert (dst / "model_1545.pt").read_bytes() == b"ckpt1545"


def test_a_replaced_stash_leaves_no_scratch_folder_beside_it(tmp_path):
    runs, out = tmp_path / "runs", tmp_path / "in_progress"
    run = _run(runs, "dash_flat_hybrid", [100])
    stash(runs, out, every_s=0)
    (run / "model_200.pt").write_bytes(b"ckpt200")
    _age(run / "model_200.pt", 30)
    stash(runs, out, every_s=0)
    assert sorted(p.name for p in (out / "dash_flat_hybrid").iterdir()) == ["seed1"]
    assert sorted(p.name for p in (out / "dash_flat_hybrid" / "seed1").iterdir()) == [
        "RESUME.md", "config.yaml", "model_200.pt", "training.csv"]
