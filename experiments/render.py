"""Render one robot driven by a policy (or the MPC) to a GIF, headless.

    python -m experiments.render --checkpoint runs/paper/velocity_flat_proposed/seed1/policy.pt \\
        --task velocity --terrain flat --controller proposed --out x.gif --seconds 4
    python -m experiments.render --task velocity --terrain flat --controller mpc --out mpc.gif

One robot in a RobotBatch built from the same Hydra config as training and evaluation;
PyBullet's CPU tiny renderer at 320x240 with a camera following the trunk; one frame
every 2nd policy step (policy step 0.02 s -> 25 fps). Deterministic policy actions.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import imageio
import torch

from a1_softmix.cli import die
from a1_softmix.config import compose_config, group_options
from a1_softmix.control.stack import ABLATIONS
from a1_softmix.errors import ConfigError
from experiments.rollout import one_robot_rollout, policy_dt

WIDTH, HEIGHT = 320, 240


def make_cfg(task: str, terrain: str, controller: str, overrides: list[str] = ()):
    return compose_config([f"+task={task}", f"terrain={terrain}", f"controller={controller}",
                           "env.sim.visual_shapes=true", *overrides])


def render(cfg, checkpoint: str | None, out: Path, seconds: float, seed: int = 0,
           command: list[float] | None = None, every: int = 2, yaw: float = 50.0) -> int:
    """Roll out one robot for ``seconds`` and write the GIF; returns the number of frames."""
    frames = []

    def grab(k: int, world) -> None:
        if k % every == 0:
            frames.append(world.camera_image(0, yaw, WIDTH, HEIGHT))

    one_robot_rollout(cfg, checkpoint, seconds, seed, grab, command)
    out.parent.mkdir(parents=True, exist_ok=True)
    imageio.mimsave(out, frames, format="GIF", duration=1000.0 * every * policy_dt(cfg), loop=0)  # ms per frame
    return len(frames)


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--checkpoint", default=None, help="policy.pt or model_<it>.pt (not for controller=mpc)")
    ap.add_argument("--task", default="velocity", choices=group_options("task"))
    ap.add_argument("--terrain", default="flat", choices=group_options("terrain"))
    ap.add_argument("--controller", default="proposed", choices=group_options("controller"))
    ap.add_argument("--ablation", default="none", choices=ABLATIONS)
    ap.add_argument("--out", type=Path, default=Path("render.gif"))
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--seed", type=int, default=0, help="the robot's reset and command stream")
    ap.add_argument("--command", type=float, nargs=3, default=None, metavar=("VX", "VY", "WZ"),
                    help="fixed velocity command [m/s, m/s, rad/s] (default: drawn from the task's ranges)")
    ap.add_argument("--yaw", type=float, default=50.0, help="camera yaw around the trunk [deg]")
    ap.add_argument("--override", action="append", default=[], help="extra Hydra override (repeatable)")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    cfg = make_cfg(a.task, a.terrain, a.controller, [f"ablation={a.ablation}", *a.override])
    n = render(cfg, a.checkpoint, a.out, a.seconds, a.seed, a.command, yaw=a.yaw)
    print(f"wrote {a.out} ({n} frames, {WIDTH}x{HEIGHT}, 25 fps)")


if __name__ == "__main__":
    try:
        main()
    except ConfigError as e:
        die(str(e))
