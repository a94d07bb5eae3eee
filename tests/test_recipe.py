"""Training recipes (conf/train/): isaacgymenvs (the paper's rl_games settings) and legged_gym."""

from __future__ import annotations

import pytest
import torch
from omegaconf import OmegaConf

from a1_softmix.ppo import BoundedPPO, ValueNormalizer, bounds_loss
from tests.conftest import make_cfg, run_module

RECIPES = ["isaacgymenvs", "legged_gym"]
SMOKE = ["+task=velocity", "scale=smoke", "env.num_workers=0", "env.num_envs=8", "train.num_steps_per_env=8"]


def test_the_bounds_loss_is_zero_inside_plus_minus_1_1_and_the_square_beyond():
    inside = torch.tensor([[0.0, 1.1, -1.1, 0.7]])
    assert bounds_loss(inside).item() == 0.0
    assert bounds_loss(torch.tensor([[1.5]])).item() == pytest.approx(0.16)
    assert bounds_loss(torch.tensor([[-2.0]])).item() == pytest.approx(0.81)
    # summed over action dims, averaged over the batch
    assert bounds_loss(torch.tensor([[1.5, -2.0, 0.3]])).item() == pytest.approx(0.97)
    assert bounds_loss(torch.tensor([[1.5, -2.0], [0.0, 0.0]])).item() == pytest.approx(0.485)


def test_the_value_normaliser_round_trips_and_tracks_the_returns():
    vn = ValueNormalizer()
    x = torch.linspace(-3.0, 7.0, 1000).unsqueeze(1)
    for _ in range(50):
        vn.update(x)
    y = vn.normalize(x)
    assert abs(y.mean().item()) < 0.05 and abs(y.std().item() - 1.0) < 0.05
    assert torch.allclose(vn.denormalize(y), x, atol=1e-4)


def test_the_value_normaliser_pools_batches_with_its_prior_as_one_sample_of_mean_0_variance_1():
    """rl_games' running statistics by hand: the prior (count 1, mean 0, var 1), then the
    batches [0, 2] and [10]: mean (0 + 0 + 2 + 10) / 4 = 3, variance
    ((1 + 3^2) + 3^2 + 1^2 + 7^2) / 4 = 17.25."""
    vn = ValueNormalizer()
    vn.update(torch.tensor([[0.0], [2.0]]))
    assert vn.running_mean.item() == pytest.approx(2 / 3) and vn.running_var.item() == pytest.approx(11 / 9)
    vn.update(torch.tensor([[10.0]]))
    assert (vn.running_mean.item(), vn.running_var.item(), vn.count.item()) == pytest.approx((3.0, 17.25, 4.0))


def test_the_default_recipe_is_the_papers_and_legged_gym_keeps_the_old_settings():
    cfg = make_cfg("+task=velocity")
    assert cfg.train.recipe == "isaacgymenvs"
    a = cfg.train.algorithm
    assert a.class_name == "a1_softmix.ppo:BoundedPPO" and a.bounds_loss_coef == 0.001 and a.normalize_value
    assert (a.learning_rate, a.desired_kl, a.entropy_coef, a.value_loss_coef) == (3e-4, 0.008, 0.0, 1.0)
    assert cfg.train.actor.distribution_cfg.init_std == 1.0
    old = make_cfg("+task=velocity", "train=legged_gym").train
    assert old.recipe == "legged_gym" and old.algorithm.class_name == "a1_softmix.ppo:BoundedPPO"
    assert "bounds_loss_coef" not in old.algorithm and "normalize_value" not in old.algorithm  # plain PPO
    assert (old.algorithm.learning_rate, old.algorithm.entropy_coef, old.actor.distribution_cfg.init_std) == \
        (0.001, 0.01, 0.5)


def _runner(recipe: str, tmp_path):
    from a1_softmix.config import batch_spec
    from a1_softmix.envs.vecenv import A1VecEnv
    from a1_softmix.runner import Runner
    from a1_softmix.train import rsl_rl_config

    cfg = make_cfg(*SMOKE, f"train={recipe}")
    env = A1VecEnv(batch_spec(cfg, cfg.env.num_envs, cfg.seed, "none"), 0,
                   OmegaConf.to_container(cfg, resolve=True), 60)
    return env, Runner(env, rsl_rl_config(cfg), str(tmp_path), "cpu")


@pytest.mark.parametrize("recipe", RECIPES)
def test_each_recipe_composes_into_a_runner_that_trains_a_smoke_run(recipe, tmp_path):
    env, runner = _runner(recipe, tmp_path)
    losses = {}
    update = runner.alg.update

    def spy():
        losses.update(update())
        return losses

    runner.alg.update = spy
    before = [p.detach().clone() for p in runner.alg.actor.parameters()]
    try:
        runner.learn_with_bar(2)
    finally:
        env.close()
    assert runner.recipe == recipe
    moved = [not torch.equal(b, p) for b, p in zip(before, runner.alg.actor.parameters())]
    assert all(moved), moved  # every actor tensor (the std too) took the PPO steps
    assert {"value", "surrogate", "entropy"} <= set(losses)
    assert ("bounds" in losses) == (recipe == "isaacgymenvs")  # logged as Loss/bounds
    assert all(torch.isfinite(torch.tensor(v)) for v in losses.values())
    saved = torch.load(tmp_path / "model_1.pt", weights_only=True)
    assert saved["infos"]["recipe"] == recipe


def test_the_bounds_loss_enters_the_ppo_update_and_pulls_the_mean_back(tmp_path):
    env, runner = _runner("isaacgymenvs", tmp_path)
    alg = runner.alg
    try:
        assert isinstance(alg, BoundedPPO)
        head = alg.actor.mlp[-1]
        with torch.no_grad():
            head.weight.zero_()
            head.bias.fill_(2.0)  # every action mean at 2.0: 0.81 per action dim
        alg.symmetry.mirror_loss_coeff = 1000.0  # the bounds term dominates the gradient
        alg.schedule = "fixed"  # no KL-driven lr cut: this test is about the gradient's direction
        losses = {}
        update = alg.update
        alg.update = lambda: losses.update(update()) or losses
        runner.learn(1)
    finally:
        env.close()
    # 0.81 per dim on the first mini-batch, less on later ones as the means come back
    assert 0.0 < losses["bounds"] <= 0.81 * env.num_actions + 1e-4
    # every action mean's bias pulled back towards the bound (the head's weights move too, so
    # the means themselves vary with the observation)
    assert (head.bias.detach() < 2.0).all()


def test_the_critic_predicts_normalised_values_and_ppo_reads_them_denormalised(tmp_path):
    env, runner = _runner("isaacgymenvs", tmp_path)
    alg = runner.alg
    try:
        obs = env.get_observations()
        vn = alg.value_normalizer
        vn.running_mean.fill_(10.0)
        vn.running_var.fill_(4.0)
        with torch.no_grad():
            raw = alg.critic.mlp(alg.critic.get_latent(obs))
            seen = alg.critic(obs)  # what act() and compute_returns() get
    finally:
        env.close()
    assert torch.allclose(seen, vn.denormalize(raw)) and torch.allclose(seen, raw.clamp(-5, 5) * 2.0 + 10.0,
                                                                          atol=1e-4)
    assert "value_normalizer.running_mean" in alg.save()["critic_state_dict"]


def test_a_checkpoint_resumes_under_its_recipe_and_refuses_another(tmp_path):
    args = [*SMOKE, "env.num_envs=4", "train.num_steps_per_env=4", "eval.num_workers=0"]
    r = run_module("a1_softmix.train", *args, "train.max_iterations=1", cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    r = run_module("a1_softmix.train", *args, "train=legged_gym", "train.max_iterations=2", cwd=tmp_path,
                   timeout=120)
    assert r.returncode == 2, r.stderr[-2000:]
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and "train=legged_gym" in err[0] and "train=isaacgymenvs" in err[0], r.stderr
    r = run_module("a1_softmix.train", *args, "train.max_iterations=2", cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "resumed from" in r.stdout and "model_0.pt at iteration 1" in r.stdout


NOW = {"train": "isaacgymenvs", "actuator": "a1_motor", "env.sim.dt": 0.0025, "env.sim.decimation": 8,
       "env.sim.cone_friction": False}


def test_an_old_checkpoint_counts_as_legged_gym_on_the_old_physics():
    from a1_softmix.errors import ConfigError
    from a1_softmix.physics_setup import LEGACY, LEGACY_RECIPE
    from a1_softmix.train import check_setup

    OLD_SETUP = {"train": LEGACY_RECIPE, **LEGACY}  # noqa: N806 - the legacy record, pybullet engine included

    old = {"wall_s_total": 1.0, "commits": ["abc"]}
    check_setup(old, OLD_SETUP, "model_3.pt", "")
    check_setup(None, OLD_SETUP, "model_3.pt", "")
    with pytest.raises(ConfigError, match="train=isaacgymenvs: model_3.pt was trained with train=legged_gym"):
        check_setup(old, NOW, "model_3.pt", "")
    with pytest.raises(ConfigError, match="env.sim.dt=0.0025: model_3.pt was trained with env.sim.dt=0.005"):
        check_setup(old, {**OLD_SETUP, "env.sim.dt": 0.0025}, "model_3.pt", "")


def test_a_checkpoint_refuses_to_resume_under_another_actuator_or_physics_step():
    from a1_softmix.errors import ConfigError
    from a1_softmix.train import check_setup

    saved = {"recipe": "isaacgymenvs", "setup": NOW}
    check_setup(saved, NOW, "model_3.pt", "")
    with pytest.raises(ConfigError, match="actuator=ideal: model_3.pt was trained with actuator=a1_motor"):
        check_setup(saved, {**NOW, "actuator": "ideal"}, "model_3.pt", "")
    with pytest.raises(ConfigError, match="env.sim.cone_friction=True: model_3.pt was trained with"):
        check_setup(saved, {**NOW, "env.sim.cone_friction": True}, "model_3.pt", "")
    # recorded between the actuator models and the setup record: only what it names is checked
    check_setup({"recipe": "isaacgymenvs", "actuator": "a1_motor"}, NOW, "model_3.pt", "")


def test_a_checkpoint_without_rotors_refuses_to_resume_with_them():
    """Records from before actuator.armature existed had no rotors: 0.0."""
    from a1_softmix.errors import ConfigError
    from a1_softmix.train import check_setup

    check_setup({"recipe": "isaacgymenvs", "setup": NOW}, {**NOW, "actuator.armature": 0.0}, "model_3.pt", "")
    with pytest.raises(ConfigError, match="actuator.armature=0.01: model_3.pt was trained with actuator.armature=0.0"):
        check_setup({"recipe": "isaacgymenvs", "setup": NOW}, {**NOW, "actuator.armature": 0.01}, "model_3.pt", "")


def test_a_run_names_its_network_in_its_command_and_refuses_to_resume_as_another(tmp_path):
    """The network is in the run's name, but a run dir given by hand (hydra.run.dir) holds
    whatever was trained there: resuming the per-group-heads run as the paper's MLP must stop
    in one line before any work, not fail on the checkpoint's shapes."""
    import json

    run = tmp_path / "heads_run"
    args = [*SMOKE, "+task=dash", "env.num_envs=4", "train.num_steps_per_env=4", f"hydra.run.dir={run}",
            "train.export=[]"]
    args.remove("+task=velocity")
    r = run_module("a1_softmix.train", *args, "+actor=group_heads", "train.max_iterations=1", cwd=tmp_path,
                   timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["command"].endswith(" +actor=group_heads"), summary["command"]
    assert summary["setup"]["arch"] == "_heads256x128-p64-t64x64"
    r = run_module("a1_softmix.train", *args, "train.max_iterations=2", cwd=tmp_path, timeout=120)
    assert r.returncode == 2, r.stderr[-2000:]
    err = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(err) == 1 and "the paper's network" in err[0] and "'heads256x128-p64-t64x64'" in err[0], r.stderr
    assert not (run / "model_1.pt").exists()
    # evaluated from its checkpoint with a command that names neither the heads nor the task:
    # the network is the one saved beside it
    r = run_module("a1_softmix.evaluate", f"checkpoint={run / 'model_0.pt'}", "scale=smoke", "eval.num_envs=2",
                   "eval.num_workers=0", "eval.episode_s=0.2", "eval.traces=false", cwd=tmp_path, timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]


def test_the_network_overrides_are_picked_from_a_command_line():
    from a1_softmix.config import arch_overrides

    given = ["+task=dash", "controller.granularity=leg", "train.actor.hidden_dims=[128,64,32]", "+actor=group_heads",
             "train.max_iterations=5", "controller=proposed", "actor_x=1"]
    assert arch_overrides(given) == ["controller.granularity=leg", "train.actor.hidden_dims=[128,64,32]",
                                     "+actor=group_heads"]
