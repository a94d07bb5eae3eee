"""The ground is part of a run's physics: its friction and restitution name the run, reproduce
it from its summary's command, are checked on resume and are taken from the checkpoint by an
evaluation; an evaluation on another floor goes to a folder that says so."""

from __future__ import annotations

import json

import pytest

from a1_softmix.config import override_args, physics_of
from a1_softmix.errors import ConfigError
from a1_softmix.physics_setup import training_setup
from tests.conftest import exported_policy, make_cfg, run_module

TINY = ["scale=smoke", "env.num_envs=2", "env.num_workers=0", "eval.num_workers=0", "eval.num_envs=2",
        "eval.episode_s=0.2", "eval.traces=false"]


def test_a_run_on_another_floor_is_named_for_it_and_its_command_names_it():
    cfg = make_cfg("+task=dash", "terrain.friction=1.6", "env.sim.engine=mujoco", "actuator=a1_dc_motor")
    assert cfg.run_name == "dash_flat_proposed_mujoco_a1_dc_motor_friction1.6"
    assert override_args(physics_of(cfg)) == " env.sim.engine=mujoco actuator=a1_dc_motor terrain.friction=1.6"
    assert training_setup(cfg)["terrain.friction"] == 1.6 and training_setup(cfg)["terrain.restitution"] == 0.0
    assert make_cfg("+task=dash").run_name == "dash_flat_proposed"  # the paper's ground adds nothing
    assert make_cfg("+task=dash", "terrain.restitution=0.5").run_name == "dash_flat_proposed_restitution0.5"


def test_parse_run_name_keeps_a_run_on_another_floor_out_of_the_tables():
    from experiments.report.runs import parse_run_name

    assert parse_run_name("dash_flat_proposed_friction1.6") is None
    assert parse_run_name("dash_flat_proposed_mujoco_a1_dc_motor_friction1.6") is None
    assert parse_run_name("dash_flat_proposed") == ("dash", "flat", "proposed")


def test_resuming_on_another_floor_is_refused_in_one_line():
    from a1_softmix.train import check_setup

    was = training_setup(make_cfg("+task=dash", "terrain.friction=1.6"))
    with pytest.raises(ConfigError, match=r"terrain.friction=10.0: model_5.pt was trained with terrain.friction=1.6"):
        check_setup({"setup": was}, training_setup(make_cfg("+task=dash")), "model_5.pt", "resume it with that")
    old = {k: v for k, v in was.items() if not k.startswith("terrain.")}  # recorded before the ground was
    check_setup({"setup": old}, training_setup(make_cfg("+task=dash")), "model_5.pt", "")  # the paper's: passes


def test_a_checkpoint_is_evaluated_on_its_own_floor_and_another_floor_gets_a_folder_of_its_own(tmp_path):
    run = tmp_path / "runs" / "smoke" / "velocity_flat_joint_pd_friction1.6" / "seed1"
    run.mkdir(parents=True)
    (run / "config.yaml").write_text("task: {name: velocity}\nterrain: {name: flat, friction: 1.6}\n"
                                     "controller: {name: joint_pd}\nactuator: {name: a1_motor}\n"
                                     "env: {sim: {dt: 0.0025, decimation: 8}}\n")
    exported_policy(run / "policy.pt")
    for extra, tag in (([], "none_n2_ep0.2s"), (["terrain.friction=10"], "none_friction10_n2_ep0.2s")):
        r = run_module("a1_softmix.evaluate", f"checkpoint={run / 'policy.pt'}", *TINY, *extra, cwd=tmp_path,
                       timeout=120)
        assert r.returncode == 0, r.stderr[-2000:]
        m = json.loads((run / "eval" / tag / "metrics.json").read_text())
        friction = 10.0 if extra else 1.6
        assert m["physics"]["terrain.friction"] == friction
        assert m["physics_overrides"] == ({} if extra else {"terrain.friction": 1.6})
    assert sorted(p.name for p in (run / "eval").iterdir()) == ["none_friction10_n2_ep0.2s", "none_n2_ep0.2s"]
