"""Do loaded toes slide? Coulomb's law, checked on a policy's contacts.

    python -m experiments.toe_slip --checkpoint results/probes/actors/dt5ms_probe_it700.pt --task dash [overrides]

One robot, deterministic actions, 5 s (the first second skipped). For every toe contact
point after each policy step: the normal force N, the friction force |Ft| and the horizontal
speed of the toe's material point at the contact (v + ω × r). Grouped by load, a toe that
slides under Coulomb friction has |Ft| = μN; one that slides with |Ft| < μN shows a friction
model that lets it (PyBullet's implicit cone did: results/STATUS.md). Extra arguments are
Hydra overrides (env.sim.dt=0.005 env.sim.decimation=4, env.sim.cone_friction=true, ...).
"""

from __future__ import annotations

import json

import numpy as np
import torch

from a1_softmix.sim.bullet import pb
from experiments.render import make_cfg
from experiments.rollout import one_robot_parser, one_robot_rollout, policy_dt

LOAD_BINS = [(1.0, 10.0), (10.0, 50.0), (50.0, 200.0), (200.0, np.inf)]  # normal force [N]


def measure(cfg, checkpoint: str, seconds: float, seed: int) -> dict:
    skip = int(round(1.0 / policy_dt(cfg)))
    rows = []
    toes: list[int] = []

    def record(k: int, c: int, body: int) -> None:
        if not toes:
            names = {pb.getJointInfo(body, j, physicsClientId=c)[12].decode(): j
                     for j in range(pb.getNumJoints(body, physicsClientId=c))}
            toes.extend(names[n] for n in ("FR_toe", "FL_toe", "RR_toe", "RL_toe"))
        if k < skip:
            return
        for cp in pb.getContactPoints(bodyA=body, physicsClientId=c):
            if cp[3] not in toes:
                continue
            ls = pb.getLinkState(body, cp[3], computeLinkVelocity=1, computeForwardKinematics=1, physicsClientId=c)
            v, w, p = np.array(ls[6]), np.array(ls[7]), np.array(ls[0])
            vc = v + np.cross(w, np.array(cp[5]) - p)
            rows.append((cp[9], float(np.hypot(cp[10], cp[12])), float(np.hypot(vc[0], vc[1]))))

    one_robot_rollout(cfg, checkpoint, seconds, seed, record)
    r = np.array(rows) if rows else np.zeros((0, 3))
    out = {"toe_contact_points": int(len(r))}
    for lo, hi in LOAD_BINS:
        m = (r[:, 0] > lo) & (r[:, 0] <= hi)
        if m.any():
            out[f"normal {lo:g}-{hi:g} N"] = {
                "points": int(m.sum()), "slip_median_m_s": round(float(np.median(r[m, 2])), 3),
                "slip_mean_m_s": round(float(r[m, 2].mean()), 3),
                "friction_over_normal_median": round(float(np.median(r[m, 1] / r[m, 0])), 3)}
    return out


def main(argv: list[str] | None = None) -> dict:
    ap = one_robot_parser(__doc__)
    a, overrides = ap.parse_known_args(argv)
    torch.set_num_threads(1)
    cfg = make_cfg(a.task, a.terrain, a.controller, ["env.sim.visual_shapes=false", *overrides])
    out = measure(cfg, a.checkpoint, a.seconds, a.seed)
    print(json.dumps(out, indent=1))
    return out


if __name__ == "__main__":
    main()
