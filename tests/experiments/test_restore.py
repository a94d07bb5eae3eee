"""experiments.restore: results/ back into runs/paper, so the pipeline carries on from it."""

from pathlib import Path

import pytest

from experiments.restore import main, restore


def _collected(results: Path, name: str, seed: int = 1) -> Path:
    run = results / "runs" / name / f"seed{seed}"
    (run / "eval" / "none").mkdir(parents=True)
    for f, text in [("summary.json", '{"iterations": 2000}'), ("policy.pt", "P"), ("config.yaml", "seed: 1\n"),
                    ("eval/none/metrics.json", '{"fingerprint": "f"}')]:
        (run / f).write_text(text)
    return run


def _stash(results: Path, name: str, it: int) -> Path:
    st = results / "in_progress" / name / "seed2"
    st.mkdir(parents=True)
    for f in (f"model_{it}.pt", "training.csv", "RESUME.md"):
        (st / f).write_text(f)
    return st


def test_a_collected_run_comes_back_whole_and_a_file_already_there_is_kept(tmp_path):
    results, runs = tmp_path / "results", tmp_path / "runs" / "paper"
    _collected(results, "velocity_flat_proposed")
    (runs / "velocity_flat_proposed" / "seed1").mkdir(parents=True)
    (runs / "velocity_flat_proposed" / "seed1" / "policy.pt").write_text("newer")
    lines = restore(results, runs)
    d = runs / "velocity_flat_proposed" / "seed1"
    assert (d / "summary.json").read_text() == '{"iterations": 2000}'
    assert (d / "eval" / "none" / "metrics.json").exists() and (d / "config.yaml").exists()
    assert (d / "policy.pt").read_text() == "newer"
    assert lines == [f"restored {d} (3 files)"]
    assert restore(results, runs) == []  # a second time: nothing left to copy


def test_a_run_that_is_training_is_left_alone(tmp_path):
    results, runs = tmp_path / "results", tmp_path / "runs" / "paper"
    _collected(results, "dash_flat_hybrid")
    d = runs / "dash_flat_hybrid" / "seed1"
    d.mkdir(parents=True)
    (d / "model_300.pt").write_text("x")  # retraining, no summary yet
    assert restore(results, runs) == [f"kept {d}: it is training"]
    assert sorted(p.name for p in d.iterdir()) == ["model_300.pt"]



def test_a_training_before_its_first_checkpoint_is_left_alone_too(tmp_path):
    results, runs = tmp_path / "results", tmp_path / "runs" / "paper"
    _collected(results, "dash_flat_hybrid")
    d = runs / "dash_flat_hybrid" / "seed1"
    d.mkdir(parents=True)
    (d / "training.csv").write_text("iteration\n0\n")  # started, model_50.pt not yet written
    assert restore(results, runs) == [f"kept {d}: it is training"]
    assert sorted(p.name for p in d.iterdir()) == ["training.csv"]

def test_a_stash_comes_back_unless_the_run_is_as_far_or_finished(tmp_path):
    results, runs = tmp_path / "results", tmp_path / "runs" / "paper"
    _stash(results, "velocity_uneven_proposed", 1200)
    _stash(results, "velocity_uneven_hybrid", 1100)
    _stash(results, "dash_flat_proposed", 900)
    ahead = runs / "velocity_uneven_hybrid" / "seed2"
    ahead.mkdir(parents=True)
    (ahead / "model_1150.pt").write_text("x")
    done = runs / "dash_flat_proposed" / "seed2"
    done.mkdir(parents=True)
    (done / "summary.json").write_text("{}")
    lines = restore(results, runs)
    back = runs / "velocity_uneven_proposed" / "seed2"
    assert sorted(p.name for p in back.iterdir()) == ["model_1200.pt", "training.csv"]  # not RESUME.md
    assert sorted(p.name for p in ahead.iterdir()) == ["model_1150.pt"]
    assert not (done / "model_900.pt").exists()
    assert f"restored {back} at iteration 1200 (the training resumes from it)" in lines
    assert f"kept {ahead}: it is as far or finished" in lines and f"kept {done}: it is as far or finished" in lines


def test_a_folder_without_runs_is_refused_in_one_line(tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["--results", str(tmp_path)])
    assert "--results" in capsys.readouterr().err
