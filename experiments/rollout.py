"""One robot driven by a policy (or the MPC), for the scripts that look at a single robot:
render (GIFs), contact_check (contacts, penetration, real travel), joint_range and toe_slip."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Callable

from omegaconf import OmegaConf

from a1_softmix.config import batch_spec, group_options
from a1_softmix.control.stack import ControllerStack
from a1_softmix.envs.batch import RobotBatch, allocate
from a1_softmix.observations import OBS_DIM
from a1_softmix.policy import load_policy


def one_robot_rollout(cfg, checkpoint: str | None, seconds: float, seed: int,
                      on_step: Callable[[int, int, int], None], command: list[float] | None = None) -> int:
    """Drive one robot for ``seconds`` with deterministic policy actions (none for the MPC).

    After every policy step k, calls ``on_step(k, client, body)`` with the robot's PyBullet
    client and body id. Returns the episode length at the end, in policy steps: smaller
    than the steps simulated when the robot fell and was reset.
    """
    spec = batch_spec(cfg, 1, seed, cfg.ablation)
    if command is not None:  # one fixed command, as evaluate's eval.command does
        spec.task.commands = {k: [float(v), float(v)] for k, v in zip(("vx", "vy", "wz"), command)}
    stack = ControllerStack(spec.controller, 1, spec.sim.dt, cfg.ablation)
    policy = None
    if stack.action_dim > 0:
        if not checkpoint:
            raise SystemExit(f"controller={cfg.controller.name} needs --checkpoint (policy.pt or model_<it>.pt)")
        actor_cfg = OmegaConf.to_container(cfg.train.actor, resolve=True)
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
            on_step(k, world.client, world.bodies[0])
        return int(batch.buf["ep_len"][0])
    finally:
        batch.close()


def policy_dt(cfg) -> float:
    """Seconds per policy step: physics dt x decimation."""
    return float(cfg.env.sim.dt) * int(cfg.env.sim.decimation)


def one_robot_parser(doc: str) -> argparse.ArgumentParser:
    """The arguments every one-robot script shares: the policy, task, terrain, controller,
    seconds and seed (the first paragraph of ``doc`` describes the script)."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--checkpoint", required=True)
    ap.add_argument("--task", default="dash", choices=group_options("task"))
    ap.add_argument("--terrain", default="flat", choices=group_options("terrain"))
    ap.add_argument("--controller", default="proposed", choices=group_options("controller"))
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--seed", type=int, default=0)
    return ap


def measure_main(doc: str, module: str, measure: Callable, argv: list[str] | None,
                 overrides: list[str] = ()) -> dict:
    """The command line of a one-robot measurement: parse ``one_robot_parser(doc)`` plus
    ``--out``, run ``measure(cfg, checkpoint, seconds, seed) -> dict`` on one torch thread,
    print its JSON and, with ``--out``, write it with its setup (the command, the commit)."""
    import torch

    from a1_softmix import cli
    from experiments.render import make_cfg  # render imports this module

    ap = one_robot_parser(doc)
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON here, with its setup")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = measure(make_cfg(a.task, a.terrain, a.controller, list(overrides)), a.checkpoint, a.seconds, a.seed)
    print(json.dumps(out, indent=1))
    if a.out is not None:
        cli.write_with_setup(a.out, out, module, argv, checkpoint=a.checkpoint, seed=a.seed)
    return out
