"""One robot driven by a policy (or the MPC), for the scripts that look at a single robot
(render.py's GIFs)."""

from __future__ import annotations

from typing import Callable

from omegaconf import OmegaConf

from a1_softmix import heads
from a1_softmix.config import batch_spec, fixed_command
from a1_softmix.control.stack import stack_layout
from a1_softmix.envs.batch import RobotBatch, allocate
from a1_softmix.observations import OBS_DIM
from a1_softmix.policy import load_policy


def one_robot_rollout(cfg, checkpoint: str | None, seconds: float, seed: int,
                      on_step: Callable[[int, object], None], command: list[float] | None = None) -> int:
    """Drive one robot for ``seconds`` with deterministic policy actions (none for the MPC).

    After every policy step k, calls ``on_step(k, world)`` with the World (sim/world.py) that
    holds the robot (robot 0 of it). Returns the episode length at the end, in policy steps: smaller
    than the steps simulated when the robot fell and was reset.
    """
    spec = batch_spec(cfg, 1, seed, cfg.ablation)
    if command is not None:  # one fixed command, as evaluate's eval.command does
        spec.task.commands = fixed_command(command)
    stack = stack_layout(spec.controller)
    policy = None
    if stack.action_dim > 0:
        if not checkpoint:
            raise SystemExit(f"controller={cfg.controller.name} needs --checkpoint (policy.pt or model_<it>.pt)")
        actor_cfg = heads.actor_config(OmegaConf.to_container(cfg.train.actor, resolve=True), stack)
        policy = load_policy(checkpoint, OBS_DIM, stack.action_dim, actor_cfg)
    buffers = allocate(spec)
    batch = RobotBatch(spec, 0, 1, buffers)
    world = batch.worlds[0][0]
    steps = max(1, int(round(seconds / policy_dt(cfg))))
    try:
        batch.reset_all()
        for k in range(steps):
            if policy is not None:
                buffers["action"][:] = policy(buffers["obs"])
            batch.step()
            on_step(k, world)
        return int(batch.buf["ep_len"][0])
    finally:
        batch.close()


def policy_dt(cfg) -> float:
    """Seconds per policy step: physics dt x decimation."""
    return float(cfg.env.sim.dt) * int(cfg.env.sim.decimation)
