"""A checkpoint is data: every .pt the project reads is unpickled with weights_only=True, and a
file that asks for code is refused in one line with nothing run (evaluate, resume, the stash).
An exported TorchScript policy.pt is read the same way: its weights only, never its code."""

from __future__ import annotations

import copy
import pickle
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from omegaconf import OmegaConf

from a1_softmix import checkpoints, policy, script_weights
from a1_softmix.errors import ConfigError
from a1_softmix.observations import OBS_DIM
from tests.conftest import ROOT, Payload, crafted_checkpoint, exported_policy, make_cfg, run_module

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


def _joint_pd_actor() -> dict:
    return OmegaConf.to_container(make_cfg("+task=velocity", "controller=joint_pd").train.actor, resolve=True)


def test_every_policy_pt_in_results_and_the_fixtures_reads_as_data_to_the_weights_torch_jit_load_gives():
    found = [p for d in ("results", "tests/fixtures") for p in sorted((ROOT / d).rglob("*.pt")) if policy.is_torchscript(p)]
    assert len(found) >= 40  # the committed runs' exports and the dash exploit fixture
    for p in found:
        got, want = script_weights.state_dict(p), torch.jit.load(str(p)).state_dict()  # the oracle runs it; we do not
        assert sorted(got) == sorted(want), p
        assert all(got[k].dtype == want[k].dtype and torch.equal(got[k], want[k]) for k in want), p


class _Raises(torch.nn.Module):
    """An actor's weights under code that fails if it runs."""

    def __init__(self, actor):
        super().__init__()
        self.obs_normalizer, self.mlp = copy.deepcopy(actor.obs_normalizer), copy.deepcopy(actor.mlp)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        raise RuntimeError("the archive's code ran")


def test_the_code_inside_a_policy_pt_never_runs_only_its_weights_are_read(tmp_path):
    path = exported_policy(tmp_path / "policy.pt", 0.25, code=_Raises)
    with pytest.raises(Exception, match="the archive's code ran"):  # the code is live...
        torch.jit.load(str(path))(torch.zeros(1, OBS_DIM))
    act = policy.load_policy(path, OBS_DIM, 12, _joint_pd_actor())(np.ones((3, OBS_DIM), np.float32))
    np.testing.assert_array_equal(act, np.full((3, 12), 0.25, np.float32))  # ...and the evaluator's actions are the weights'


def test_a_policy_pt_whose_data_asks_for_a_function_is_refused_naming_it_with_nothing_run(tmp_path, standing_policy):
    marker, crafted = tmp_path / "ran", tmp_path / "policy.pt"
    with zipfile.ZipFile(standing_policy) as src, zipfile.ZipFile(crafted, "w") as dst:
        for n in src.namelist():
            dst.writestr(n, pickle.dumps(Payload(marker), protocol=2) if n.endswith("/data.pkl") else src.read(n))
    assert policy.is_torchscript(crafted)
    with pytest.raises(ConfigError) as e:
        policy.load_policy(crafted, OBS_DIM, 12, _joint_pd_actor())
    msg = str(e.value)
    assert msg.startswith(f"checkpoint={crafted}: refused") and "io.open" in msg and "\n" not in msg
    assert not marker.exists()


def test_a_policy_pt_of_another_network_is_one_config_error(standing_policy):
    with pytest.raises(ConfigError, match=r"checkpoint=.*stand\.pt: its network does not fit this controller \(38 actions"):
        policy.load_policy(standing_policy, OBS_DIM, 38, _joint_pd_actor())
