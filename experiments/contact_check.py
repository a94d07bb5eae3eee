"""Where a policy touches the ground, how deep, and how far it really travels.

    python -m experiments.contact_check --checkpoint results/runs/dash_flat_proposed/seed1/policy.pt --task dash

One robot, deterministic actions, the training config. Prints the world-frame distance
covered from 1 s to the end (so the speed is independent of body-frame velocity readings),
the trunk height range, the contact count per link and the contact penetration depth
(PyBullet's contact distance; negative = inside the ground). A speed far above what an A1
can run (about 3.3 m/s) with centimetre penetration is a simulator exploit, not a gait.
"""

from __future__ import annotations

import collections

import numpy as np

from a1_softmix.sim.bullet import pb
from experiments.rollout import measure_main, one_robot_rollout, policy_dt

SETTLE_S = 1.0  # distance is measured from here on


def check(cfg, checkpoint: str, seconds: float, seed: int) -> dict:
    settle = int(round(SETTLE_S / policy_dt(cfg)))
    per_link, depth, z, pos = collections.Counter(), [], [], {}
    names: dict[int, str] = {}

    def record(k: int, c: int, body: int) -> None:
        if not names:
            names.update({-1: "trunk"} | {j: pb.getJointInfo(body, j, physicsClientId=c)[12].decode()
                                          for j in range(pb.getNumJoints(body, physicsClientId=c))})
        pos["now"] = np.array(pb.getBasePositionAndOrientation(body, physicsClientId=c)[0])
        if k == settle:
            pos["start"] = pos["now"]
        z.append(pos["now"][2])
        for cp in pb.getContactPoints(bodyA=body, physicsClientId=c):
            per_link[names[cp[3]]] += 1
            depth.append(cp[8])

    ep_len = one_robot_rollout(cfg, checkpoint, seconds, seed, record)
    if ep_len < len(z):
        print("note: the episode ended (fall) before the end; distance is over the steps simulated")
    travelled = float(np.linalg.norm((pos["now"] - pos["start"])[:2]))
    depth = np.array(depth) if depth else np.zeros(1)
    return {"seconds_measured": seconds - SETTLE_S, "distance_m": round(travelled, 3),
            "speed_m_per_s": round(travelled / (seconds - SETTLE_S), 3),
            "trunk_z_m": [round(float(min(z)), 3), round(float(np.mean(z)), 3), round(float(max(z)), 3)],
            "contacts_per_link": dict(per_link.most_common()),
            "penetration_m": {"deepest": round(float(depth.min()), 4), "median": round(float(np.median(depth)), 4)}}


def main(argv: list[str] | None = None) -> dict:
    return measure_main(__doc__, "experiments.contact_check", check, argv)


if __name__ == "__main__":
    main()
