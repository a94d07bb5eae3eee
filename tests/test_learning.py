"""Slow learning checks (make test-slow): PPO on the real env improves the policy."""

from __future__ import annotations

import pandas as pd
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
    log = pd.read_csv(run / "training.csv")
    first, last = log.head(10), log.tail(10)
    # Untrained robots fall within about a second. After 60 iterations of the paper's recipe
    # (measured: reward x4.8 / x8.9 and episode length x2.6 / x5.1, proposed / joint-PD) they
    # must at least stay up longer and collect several times the reward: a learner that does
    # not learn stays near x1.
    gain = last.mean_reward.mean() / first.mean_reward.mean()
    longer = last.mean_episode_length.mean() / first.mean_episode_length.mean()
    assert gain >= 3.0 and longer >= 1.5, (gain, longer)
