"""Slow learning checks (make test-slow): PPO on the real env improves the policy."""

from __future__ import annotations

import json

import pytest

from tests.conftest import run_module


@pytest.mark.slow
@pytest.mark.parametrize("controller", ["joint_pd", "proposed"])
def test_ppo_raises_the_velocity_return_within_60_iterations(tmp_path, controller):
    args = ["+task=velocity", f"controller={controller}", "scale=smoke", "env.num_envs=64",
            "train.num_steps_per_env=24", "train.max_iterations=60", "train.save_interval=30"]
    r = run_module("a1_softmix.train", *args, cwd=tmp_path, timeout=1800)
    assert r.returncode == 0, r.stderr[-2000:]
    run = tmp_path / "runs" / "smoke" / f"velocity_flat_{controller}" / "seed1"
    trained = json.loads((run / "summary.json").read_text())["final_mean_reward"]
    # An untrained policy falls within about a second (mean reward ~0.1-0.3 per episode);
    # after 60 iterations the robots must at least stay up and track some of the command.
    assert trained > 2.0, trained
