"""How much contact work the ground costs, and what the plane under the uneven field does.

    python -m experiments.contact_load --robots 16 --steps 100 --amps 0.2 1.0

Steps one world of robots in this process (no workers) with random actions U(-a, a) for
each amplitude a: 0.2 is the bench's calm case, 1.0 is what PPO's exploration noise
looks like once its std passes 1. Three grounds, side by side in one run so that the
ratios hold on a busy machine:

- ``flat``: the paper's plane;
- ``uneven``: the clipped heightfield on the plane at z = 0 (what trains);
- ``uneven_low_plane``: the same with the plane moved to ``--low-plane-z``, out of reach
  of feet on the field. It is a probe, not a config: the surface is the same, and the
  lowest link z shows what the plane at 0 was still catching.

Per case: robot substeps/s (contact queries excluded), ground contact points per robot
per policy step (read once per policy step, after its last substep), and the lowest
point any link reached [m] (its AABB bottom, read at the same moments).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from pathlib import Path

import numpy as np
import torch

from a1_softmix import cli
from a1_softmix.bench import compose_cfg
from a1_softmix.config import batch_spec
from a1_softmix.envs.batch import RobotBatch, allocate
from a1_softmix.sim.bullet import pb

CASES = {"flat": ["terrain=flat"], "uneven": ["terrain=uneven"], "uneven_low_plane": ["terrain=uneven"]}


def measure(overrides: list[str], robots: int, steps: int, amp: float, plane_z: float | None,
            seed: int = 0) -> dict:
    """One case: rate [robot substeps/s], contacts per robot-step, lowest link z [m]."""
    spec = batch_spec(compose_cfg(*overrides), robots, seed)
    buffers = allocate(spec)
    batch = RobotBatch(spec, 0, robots, buffers)
    worlds = [w for w, _ in batch.worlds]
    if plane_z is not None:
        for w in worlds:  # ground[0] is the plane (sim/terrain.build_ground)
            pb.resetBasePositionAndOrientation(w.ground[0], [0, 0, plane_z], [0, 0, 0, 1],
                                               physicsClientId=w.client)
    rng = np.random.default_rng(seed)
    contacts, plane_contacts, lowest, stepping = 0, 0, np.inf, 0.0
    try:
        batch.reset_all()
        for _ in range(steps):
            buffers["action"][:] = rng.uniform(-amp, amp, buffers["action"].shape)
            t0 = time.perf_counter()
            batch.step()
            stepping += time.perf_counter() - t0
            for w in worlds:
                c = w.client
                per = [len(pb.getContactPoints(bodyA=g, physicsClientId=c)) for g in w.ground]
                contacts += sum(per)
                plane_contacts += per[0]
                for b in w.bodies:
                    for link in range(-1, pb.getNumJoints(b, physicsClientId=c)):
                        lowest = min(lowest, pb.getAABB(b, link, physicsClientId=c)[0][2])
    finally:
        batch.close()
    return {"substeps_per_s": round(robots * steps * spec.sim.decimation / stepping),
            "contacts_per_robot_step": round(contacts / (robots * steps), 2),
            "plane_contacts": plane_contacts, "lowest_link_z_m": round(float(lowest), 4)}


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robots", type=int, default=16)
    ap.add_argument("--steps", type=int, default=100, help="policy steps per case")
    ap.add_argument("--amps", type=float, nargs="+", default=[0.2, 1.0])
    ap.add_argument("--low-plane-z", type=float, default=-0.5, help="[m] the plane of uneven_low_plane")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="also write the JSON here, with its setup")
    a = ap.parse_args(argv)
    torch.set_num_threads(1)
    out = {}
    for amp in a.amps:
        cases = {name: measure(overrides, a.robots, a.steps, amp,
                               a.low_plane_z if name == "uneven_low_plane" else None, a.seed)
                 for name, overrides in CASES.items()}
        for name, case in cases.items():
            if name != "flat":
                case["over_flat"] = round(case["substeps_per_s"] / cases["flat"]["substeps_per_s"], 3)
            out[f"{name} amp={amp}"] = case
    print(json.dumps(out, indent=1))
    if a.out is not None:
        cli.write_with_setup(a.out, out, "experiments.contact_load", argv, robots=a.robots, steps=a.steps,
                             seed=a.seed, load_avg_at_end=os.getloadavg()[0])
    return out


if __name__ == "__main__":
    main()
