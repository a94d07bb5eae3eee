"""Every config composes, types are checked by the schema, launchers compose."""

from __future__ import annotations

import itertools
import json

import pytest
from omegaconf import OmegaConf
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ValidationError

from a1_softmix.config import group_options, validate
from a1_softmix.control.stack import stack_layout
from tests.conftest import make_cfg, run_module


@pytest.mark.parametrize(
    "task,terrain,controller",
    list(itertools.product(group_options("task"), group_options("terrain"), group_options("controller"))),
)
def test_every_task_terrain_controller_combination_composes_and_validates(task, terrain, controller):
    cfg = make_cfg(f"+task={task}", f"terrain={terrain}", f"controller={controller}")
    validate(cfg)
    assert cfg.run_name == f"{task}_{terrain}_{controller}"


def test_defaults_are_the_papers_proposed_mix_at_paper_scale():
    cfg = make_cfg("+task=velocity")
    assert cfg.controller.name == "proposed" and cfg.terrain.name == "flat"
    assert cfg.env.num_envs == 256 and cfg.train.max_iterations == 2000 and cfg.train.num_steps_per_env == 24
    assert cfg.env.sim.dt == 0.0025 and cfg.env.sim.decimation == 8  # policy step 0.02 s
    assert cfg.actuator.name == "a1_motor" and cfg.train.recipe == "isaacgymenvs" and not cfg.env.sim.cone_friction
    assert cfg.train.actor.hidden_dims == [256, 128, 64] and cfg.train.actor.activation == "elu"


def test_controller_members_come_only_from_their_yaml():
    # Hydra merges YAML dicts into the schema's default: the default must add nothing.
    assert list(make_cfg("+task=velocity", "controller=mpc").controller.members) == ["mpc"]
    assert list(make_cfg("+task=velocity", "controller=hybrid").controller.members) == ["joint_position", "torque"]


def test_action_size_is_derived_from_the_controllers():
    dims = {c: stack_layout(make_cfg("+task=velocity", f"controller={c}").controller).action_dim
            for c in ("proposed", "hybrid", "joint_pd", "position_only", "mpc")}
    assert dims == {"proposed": 38, "hybrid": 24, "joint_pd": 12, "position_only": 25, "mpc": 0}


def test_schema_rejects_a_value_of_the_wrong_type():
    with pytest.raises((ValidationError, ConfigCompositionException), match="num_envs"):
        make_cfg("+task=velocity", "env.num_envs=many")


def test_smoke_scale_is_small():
    cfg = make_cfg("+task=velocity", "scale=smoke")
    assert cfg.env.num_envs <= 16 and cfg.train.max_iterations <= 5


@pytest.mark.parametrize("launcher,target", [
    ("joblib", "hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher"),
    ("submitit_slurm", "hydra_plugins.hydra_submitit_launcher.submitit_launcher.SlurmLauncher"),
    ("submitit_local", "hydra_plugins.hydra_submitit_launcher.submitit_launcher.LocalLauncher"),
])
def test_sweep_launchers_compose(launcher, target):
    from hydra import compose, initialize_config_dir

    from a1_softmix.config import CONF_DIR

    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        cfg = compose(config_name="config", overrides=["+task=velocity", f"hydra/launcher={launcher}"],
                      return_hydra_config=True)
    assert cfg.hydra.launcher._target_ == target


def test_resolved_config_is_plain_data_for_rsl_rl():
    from a1_softmix.train import rsl_rl_config

    d = rsl_rl_config(make_cfg("+task=velocity"))
    assert d["actor"]["class_name"] == "MLPModel" and d["obs_groups"]["actor"] == ["policy"]
    assert isinstance(d["algorithm"], dict) and not OmegaConf.is_config(d["algorithm"])


def test_bench_writes_every_figure_it_promises(tmp_path):
    out = tmp_path / "bench.json"
    r = run_module("a1_softmix.bench", "bench.robots=4", "bench.steps=5", "bench.paper_envs=8",
                   "bench.paper_iterations=1", "bench.mpc_seconds=0.4", f"bench.out={out}",
                   "bench.check_iterations=2", "bench.repeats=2", "env.num_envs=8", cwd=tmp_path, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    b = json.loads(out.read_text())
    for key in ("bare_substeps_per_s", "pool1_substeps_per_s", "pool2_substeps_per_s", "pool_over_bare",
                "scaling_2_over_1", "uneven_over_flat", "collect_s_per_iter", "learn_s_per_iter",
                "paper_run_minutes_flat", "paper_run_minutes_uneven", "peak_rss_mb_256", "mpc_solve_ms_median", "mpc_solve_ms_p99",
                "mpc_control_steps_per_s", "actuator_over_ideal", "train_like_uneven_over_flat",
                "bare_physics_minutes_flat", "bare_train_like_flat_substeps_per_s", "bare_standing_substeps_per_s",
                "moving_over_standing", "train_like_pool2_over_bare",
                "check_flat_s_per_it", "check_uneven_s_per_it", "predicted_flat_s_per_it",
                "check_flat_over_predicted", "check_uneven_over_predicted",
                # the second engine beside the first, in the same sitting
                "train_like_flat_mujoco_substeps_per_s", "standing_mujoco_substeps_per_s",
                "mujoco_over_pybullet_train_like", "mujoco_over_pybullet_standing", "check_flat_mujoco_s_per_it"):
        assert b[key] > 0, key
    assert set(b["ratio_spread"]) >= {"pool_over_bare", "scaling_2_over_1", "train_like_uneven_over_flat"}
    assert all(0.02 < b[k] < 50 for k in b["ratio_spread"])  # the arithmetic: the two tests below
    assert b["setup"]["actuator"] == "a1_motor"
    assert b["bare_replay_max_q_diff"] == 0.0  # the bare case is the pool's own physics


def test_bench_help_lists_its_options_and_a_bare_word_is_a_one_line_error(capsys):
    from a1_softmix import bench, cli

    assert bench.main(["--help"]) == {}
    text = capsys.readouterr().out
    assert "Throughput benchmark" in text and all(f"bench.{k}={v}" in text for k, v in bench.DEFAULTS.items())
    with pytest.raises(cli.ConfigError, match="^fast: not an override"):
        bench.main(["fast"])


def test_bench_ratios_are_medians_of_per_round_ratios_with_their_spread():
    from a1_softmix.bench import summarise_rounds
    rounds = [{"a": 2.0, "b": 1.0}, {"a": 3.0, "b": 1.0}, {"a": 9.0, "b": 3.0}]
    out = summarise_rounds(rounds, {"a_over_b": ("a", "b")})
    assert (out["a"], out["b"], out["a_over_b"]) == (3.0, 1.0, 3.0)  # ratios 2, 3, 3: not 3/1 by chance
    assert out["ratio_spread"] == {"a_over_b": [2.0, 3.0]}


def test_bench_predicts_a_paper_run_from_one_flat_iteration_and_the_uneven_slowdown():
    from a1_softmix.bench import predict_paper_run
    m = {"collect_s_per_iter": 3.0, "learn_s_per_iter": 1.0, "train_like_uneven_over_flat": 0.5,
         "check_flat_s_per_it": 6.0}
    out = predict_paper_run(m, 2000)
    assert out["predicted_flat_s_per_it"] == 4.0 and out["predicted_uneven_s_per_it"] == 7.0  # 3 / 0.5 + 1
    assert out["paper_run_minutes_flat"] == pytest.approx(4 * 2000 / 60)
    assert out["paper_run_minutes_uneven"] == pytest.approx(7 * 2000 / 60)  # 233.3
    assert out["check_flat_over_predicted"] == 1.5 and "check_uneven_over_predicted" not in out


def test_committed_results_are_not_hidden_by_gitignore():
    # The run directories (runs/) are scratch; the collected copies under results/runs/ are results.
    import shutil
    import subprocess
    from pathlib import Path

    git = shutil.which("git")
    root = Path(__file__).resolve().parent.parent
    if git is None or not (root / ".git").exists():
        pytest.skip("not a git checkout")
    check = lambda p: subprocess.run([git, "check-ignore", "-q", "--no-index", p], cwd=root).returncode  # noqa: E731
    assert check("results/runs/velocity_flat_proposed/seed1/policy.pt") == 1  # 1: not ignored
    assert check("runs/paper/velocity_flat_proposed/seed1/model_0.pt") == 0


def test_eval_directory_names_each_way_an_evaluation_is_not_the_protocol():
    from a1_softmix.evaluate import eval_tag

    def tag(*o, engine="pybullet", suffix="", friction=10.0):
        trained = {"env.sim.engine": engine, "terrain.friction": friction, "terrain.restitution": 0.0}
        return eval_tag(make_cfg("+task=velocity", *o, config_name="evaluate"), trained, suffix)

    assert tag() == "none" and tag("scale=smoke") == "none"  # each scale's own protocol
    assert tag("eval.seed=7") == "none_seed7"
    assert tag("ablation=no_torque", "eval.command=[1.6,0,0]", "eval.seed=12346") == "no_torque_cmd1.6_0_0_seed12346"
    assert tag("scale=smoke", "eval.num_envs=4", "eval.episode_s=1") == "none_n4_ep1s"
    assert tag("eval.episode_s=2") == "none_ep2s"  # 2 s is smoke's protocol, not paper's
    assert tag("env.sim.engine=mujoco") == "none_mujoco"
    assert tag("env.sim.engine=mujoco", engine="mujoco") == "none"  # a mujoco run on its own engine
    assert tag(suffix="_model_39") == "none_model_39"
    # another floor than the policy's (its recorded terrain.friction), and both at once
    assert tag("terrain.friction=1.6") == "none_friction1.6"
    assert tag(friction=1.6) == "none_friction10"
    assert tag("terrain.friction=1.6", friction=1.6) == "none"
    assert tag("env.sim.engine=mujoco", "terrain.restitution=0.2", "eval.seed=7") == "none_mujoco_restitution0.2_seed7"


def test_a_checkpoint_is_evaluated_on_the_physics_it_was_trained_on(tmp_path):
    from a1_softmix.evaluate import overrides_from_checkpoint

    old = tmp_path / "old"
    old.mkdir()
    (old / "config.yaml").write_text("task: {name: dash}\nterrain: {name: flat}\ncontroller: {name: proposed}\n"
                                     "env: {sim: {dt: 0.005, decimation: 4}}\n")
    got = overrides_from_checkpoint([f"checkpoint={old / 'policy.pt'}"])
    assert {"+task=dash", "terrain=flat", "controller=proposed"} <= set(got)
    from a1_softmix import physics_setup
    from omegaconf import OmegaConf

    assert physics_setup.of_config(OmegaConf.load(old / "config.yaml")) == {  # the physics main() replays it on
        "actuator": "ideal", "actuator.armature": 0.0, "env.sim.dt": 0.005, "env.sim.decimation": 4,
        "env.sim.cone_friction": True, "env.sim.engine": "pybullet", "actuator.braking": False,
        "actuator.curve_speed": "start", "actuator.joint_speed_clamp": None, "env.sim.mujoco.cone": "elliptic",
        "env.sim.mujoco.impratio": 1.0, "env.sim.mujoco.solref_timeconst": 0.005,
        "terrain.friction": 10.0, "terrain.restitution": 0.0}  # the paper's ground, never recorded before
    new = tmp_path / "new"
    new.mkdir()
    (new / "config.yaml").write_text("task: {name: velocity}\nterrain: {name: uneven}\ncontroller: {name: hybrid}\n"
                                     "actuator: {name: urdf}\nenv: {sim: {dt: 0.0025, decimation: 8, cone_friction: false}}\n")
    got = overrides_from_checkpoint([f"checkpoint={new / 'policy.pt'}", "terrain=uneven"])
    assert got.count("terrain=uneven") == 1 and "controller=hybrid" in got and "+task=velocity" in got


def test_a_checkpoint_lends_its_weight_granularity_to_a_command_that_names_the_task(tmp_path):
    """The granularity decides the policy's action size: a command with +task= but no
    controller.granularity still gets the checkpoint's, and one that names another is refused."""
    from a1_softmix.evaluate import overrides_from_checkpoint

    run = tmp_path / "leg"
    run.mkdir()
    (run / "config.yaml").write_text("task: {name: dash}\nterrain: {name: flat}\n"
                                     "controller: {name: proposed, granularity: leg}\nseed: 2\n")
    got = overrides_from_checkpoint([f"checkpoint={run / 'model_5.pt'}", "+task=dash"])
    assert "controller.granularity=leg" in got and "seed=2" in got and got.count("+task=dash") == 1
    mine = overrides_from_checkpoint([f"checkpoint={run / 'model_5.pt'}", "+task=dash", "controller.granularity=joint"])
    assert "controller.granularity=leg" not in mine  # named: main() refuses it against the record
