"""A checkpoint is data: every .pt the project reads is unpickled with weights_only=True, and a
file that asks for code is refused in one line with nothing run (evaluate, resume, the stash)."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from a1_softmix import checkpoints, policy
from tests.conftest import ROOT, crafted_checkpoint, run_module

SMOKE = ["scale=smoke", "env.num_workers=1", "eval.num_workers=1"]


def test_the_crafted_payload_is_live_so_the_refusals_below_mean_something(tmp_path):
    marker = tmp_path / "ran"
    path = crafted_checkpoint(tmp_path / "model_5.pt", marker)
    torch.load(path, weights_only=False)  # the unsafe read this project no longer makes
    assert marker.exists()


def test_reading_a_crafted_checkpoint_names_the_file_and_what_it_asked_for_and_runs_nothing(tmp_path):
    marker = tmp_path / "ran"
    path = crafted_checkpoint(tmp_path / "model_5.pt", marker)
    for read in (checkpoints.read, checkpoints.load):
        with pytest.raises(checkpoints.UnsafeCheckpointError) as e:
            read(path)
        msg = str(e.value)
        assert str(path) in msg and "io.open" in msg and "\n" not in msg
    with pytest.raises(checkpoints.UnsafeCheckpointError):  # the resume's fallback does not skip past it
        checkpoints.newest_readable(tmp_path)
    assert not marker.exists()


def test_evaluate_refuses_a_crafted_checkpoint_in_one_line_with_nothing_run(tmp_path):
    marker = tmp_path / "ran"
    path = crafted_checkpoint(tmp_path / "model_5.pt", marker)
    r = run_module("a1_softmix.evaluate", "+task=velocity", *SMOKE, f"checkpoint={path}", cwd=tmp_path, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and f"checkpoint={path}: refused" in lines[0] and "io.open" in lines[0], r.stderr
    assert not marker.exists()


def test_resume_refuses_a_crafted_newest_checkpoint_in_one_line_with_nothing_run(tmp_path):
    marker = tmp_path / "ran"
    run = tmp_path / "runs" / "smoke" / "velocity_flat_proposed" / "seed1"
    run.mkdir(parents=True)
    crafted_checkpoint(run / "model_5.pt", marker)
    r = run_module("a1_softmix.train", "+task=velocity", *SMOKE, cwd=tmp_path, timeout=120)
    assert r.returncode == 2
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1 and "resume=auto" in lines[0] and "model_5.pt: refused" in lines[0], r.stderr
    assert not marker.exists() and sorted(p.name for p in run.iterdir()) == ["model_5.pt"]  # nothing trained


def test_the_stash_reads_a_crafted_checkpoint_as_unreadable_and_runs_nothing(tmp_path):
    from experiments.stash import resume_note

    marker = tmp_path / "ran"
    run = tmp_path / "runs" / "velocity_flat_proposed" / "seed1"
    run.mkdir(parents=True)
    note = resume_note(run, crafted_checkpoint(run / "model_5.pt", marker), tmp_path / "runs")
    assert "could not be read" in note and "refused" in note and not marker.exists()


def _torch_pickles():
    files = sorted(p for d in ("results", "tests/fixtures") for p in (ROOT / d).rglob("*.pt"))
    return [p for p in files if not policy.is_torchscript(p)]


def test_every_checkpoint_in_results_and_the_fixtures_reads_as_data():
    """SAFE_GLOBALS is what these need (none today): a new kind of content must be listed there."""
    found = _torch_pickles()
    assert found  # the stash and the probes' actors
    for p in found:
        assert isinstance(checkpoints.load(p), dict), p
        assert torch.serialization.get_unsafe_globals_in_checkpoint(p) == [], p


def test_torchscript_policies_are_told_apart_from_checkpoints_by_their_archive(standing_policy, tmp_path):
    crafted = crafted_checkpoint(tmp_path / "model_5.pt", tmp_path / "ran")
    assert policy.is_torchscript(standing_policy) and not policy.is_torchscript(crafted)
    assert not policy.is_torchscript(Path(__file__))
