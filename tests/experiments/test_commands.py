"""runs.md names the command of every number: an evaluation's rebuilt from its metrics.json
row where the file predates recording it, checked here by hand for each kind of row."""

from __future__ import annotations

from experiments.report.commands import eval_command

EV = "python -m a1_softmix.evaluate "


def _row(**kw) -> dict:
    return {"task": "velocity", "terrain": "flat", "controller": "proposed", "seed": 2, "tag": "none",
            "ablation": "none", "engine": "pybullet", "eval_seed": 12345, **kw}


def test_a_tables_policy_in_its_own_engine_is_the_plain_command():
    assert eval_command(_row(physics_overrides={})) == EV + "+task=velocity terrain=flat controller=proposed seed=2"


def test_a_tables_policy_in_mujoco_names_the_engine_it_was_trained_on():
    got = eval_command(_row(engine="mujoco", tag="none_mujoco", physics_overrides={"env.sim.engine": "mujoco"}))
    assert got == EV + ("+task=velocity terrain=flat controller=proposed seed=2 env.sim.engine=mujoco"
                        " eval.trained_engine=pybullet")


def test_a_motor_physics_policy_in_pybullet_and_its_ablation():
    got = eval_command(_row(engine="pybullet", tag="no_torque_pybullet", ablation="no_torque", trained_engine="mujoco",
                            physics_overrides={"actuator": "a1_dc_motor"}))
    assert got == EV + ("+task=velocity terrain=flat controller=proposed seed=2 ablation=no_torque"
                        " actuator=a1_dc_motor env.sim.engine=pybullet eval.trained_engine=mujoco")
    same = eval_command(_row(engine="mujoco", trained_engine="mujoco",
                             physics_overrides={"env.sim.engine": "mujoco", "actuator": "a1_dc_motor"}))
    assert same == EV + "+task=velocity terrain=flat controller=proposed seed=2 env.sim.engine=mujoco actuator=a1_dc_motor"


def test_the_mpc_has_no_training_seed_but_its_eval_seed_and_an_older_file_its_physics():
    got = eval_command(_row(controller="mpc", seed=1, eval_seed=12346, tag="none_seed12346_n8_ep5s",
                            physics={"actuator": "a1_dc_motor", "terrain.friction": 10.0}))
    assert got == EV + ("+task=velocity terrain=flat controller=mpc actuator=a1_dc_motor eval.seed=12346"
                        " eval.num_envs=8 eval.episode_s=5")


def test_a_recorded_invocation_is_taken_as_it_is():
    assert eval_command(_row(invocation=EV + "checkpoint=x.onnx")) == EV + "checkpoint=x.onnx"
