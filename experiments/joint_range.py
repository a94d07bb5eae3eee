"""Do a policy's joints stay inside the URDF's position limits?

    python -m experiments.joint_range --checkpoint results/runs/dash_flat_proposed/seed1/policy.pt --task dash

Isaac Gym, the paper's simulator, enforces a1.urdf's joint position limits as hard articulation
limits. PyBullet enforces them too, but as soft constraints that a sustained torque pushes
through (a hip held at its full 20 N·m settles 0.06 rad past its -0.80 rad limit:
tests/test_joint_range.py), so a gait could gain range that the paper's robot does not have.
One robot, deterministic actions, the training config. Prints each joint's range over the
rollout, its limits, the share of policy steps it is more than ``TOLERANCE_RAD`` past a limit
and the furthest it goes past.
"""

from __future__ import annotations

import numpy as np

from a1_softmix.sim.bullet import pb
from experiments.rollout import measure_main, one_robot_rollout

TOLERANCE_RAD = 0.01  # below this, past a limit is the constraint's own give


def distance_past(q: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> np.ndarray:
    """q (T, J) joint angles [rad]; lower, upper (J,) limits [rad] -> (T, J) how far each angle
    lies past its nearer limit [rad], 0 inside the range."""
    return np.maximum(q - upper, 0.0) + np.maximum(lower - q, 0.0)


def measure(cfg, checkpoint: str, seconds: float, seed: int) -> dict:
    joints: dict[int, tuple[str, float, float]] = {}
    rows: list[list[float]] = []

    def record(k: int, c: int, body: int) -> None:
        if not joints:
            for j in range(pb.getNumJoints(body, physicsClientId=c)):
                info = pb.getJointInfo(body, j, physicsClientId=c)
                if info[2] == pb.JOINT_REVOLUTE:
                    joints[j] = (info[1].decode(), float(info[8]), float(info[9]))
        rows.append([pb.getJointState(body, j, physicsClientId=c)[0] for j in joints])

    ep_len = one_robot_rollout(cfg, checkpoint, seconds, seed, record)
    q = np.array(rows)
    lower, upper = (np.array([v[i] for v in joints.values()]) for i in (1, 2))
    past = distance_past(q, lower, upper)
    over = past > TOLERANCE_RAD
    share, furthest = over.mean(axis=0), past.max(axis=0)
    return {"policy_steps": len(q), "episode_len_at_end": ep_len, "tolerance_rad": TOLERANCE_RAD,
            "share_of_steps_any_joint_past": round(float(over.any(axis=1).mean()), 3),
            "joints": {name: {"range_rad": [round(float(q[:, i].min()), 3), round(float(q[:, i].max()), 3)],
                              "limits_rad": [round(lo, 3), round(hi, 3)],
                              "share_past": round(float(share[i]), 3), "furthest_past_rad": round(float(furthest[i]), 3)}
                       for i, (name, lo, hi) in enumerate(joints.values())}}


def main(argv: list[str] | None = None) -> dict:
    return measure_main(__doc__, "experiments.joint_range", measure, argv, ["env.sim.visual_shapes=false"])


if __name__ == "__main__":
    main()
