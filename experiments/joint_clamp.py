"""PyBullet's joint speed clamp: does it conserve momentum, and does a policy need it?

    python -m experiments.joint_clamp momentum
    python -m experiments.joint_clamp replay --clamp none -- +task=dash controller=proposed \
        checkpoint=<model_N.pt> eval.num_envs=4 eval.episode_s=8 eval.traces=false \
        eval.num_workers=0 hydra.run.dir=<dir>

``momentum``: one robot floats without gravity or ground while one joint is driven at the
motor curve's full torque, its direction reversed every 0.1 s (a swinging leg). No external
force acts, so the total linear momentum Σ m_i v_i of its links must stay constant. Bullet
clamps a multibody's generalised velocities after each solve (``maxJointVelocity``) without
giving the cut momentum back to the rest of the robot, so every clamped substep is an
external impulse. Prints the largest momentum change [N·s] per clamp value.

``replay``: an evaluation (``a1_softmix.evaluate``, its overrides after ``--``) with the
clamp set to ``--clamp`` rad/s, or ``none`` for PyBullet's default (100 rad/s), instead of
the actuator's smallest velocity limit; the motor curve still applies.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from a1_softmix import robot
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.bullet import pb
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import SimConfig, World

CONF = Path(__file__).resolve().parent.parent / "conf"
REVERSE_S = 0.1  # the driven joint reverses every 0.1 s
DURATION_S = 1.0


def linear_momentum(w: World) -> np.ndarray:
    """(3,) Σ m_i v_i over the trunk and every link of robot 0 [N·s]."""
    b, c = w.bodies[0], w.client
    p = pb.getDynamicsInfo(b, -1, physicsClientId=c)[0] * np.array(pb.getBaseVelocity(b, physicsClientId=c)[0])
    for j in range(pb.getNumJoints(b, physicsClientId=c)):
        m = pb.getDynamicsInfo(b, j, physicsClientId=c)[0]
        p = p + m * np.array(pb.getLinkState(b, j, computeLinkVelocity=1, physicsClientId=c)[6])
    return p


def momentum_drift(clamp: float | None, joint: int) -> tuple[float, float]:
    """(largest |Δp| [N·s], fastest joint [rad/s]) of the floating robot over DURATION_S."""
    sim = SimConfig()
    w = World(np.array([0]), 1, sim, TerrainConfig(), clamp)
    try:
        pb.setGravity(0, 0, 0, physicsClientId=w.client)
        w.reset_robots([0], [[0, 0, 3.0]], [[0, 0, 0, 1]], robot.DEFAULT_JOINT_POS[None])  # 3 m up: no ground
        motors = Actuator(ActuatorConfig())
        q, dq = np.zeros((1, 12)), np.zeros((1, 12))
        p0, drift, fastest = linear_momentum(w), 0.0, 0.0
        flip = int(round(REVERSE_S / sim.dt))
        for k in range(int(round(DURATION_S / sim.dt))):
            cmd = np.zeros((1, 12))
            cmd[0, joint] = motors.effort_limit[joint] * (1.0 if (k // flip) % 2 == 0 else -1.0)
            w.apply_torques(motors.apply(cmd, dq))
            w.step()
            w.read_joints(q, dq)
            drift = max(drift, float(np.linalg.norm(linear_momentum(w) - p0)))
            fastest = max(fastest, float(np.abs(dq).max()))
    finally:
        w.close()
    return drift, fastest


def momentum_main() -> None:
    joints = {"thigh": 1, "calf": 2}  # FR leg
    for clamp in (21.0, 28.6, None):
        for name, j in joints.items():
            drift, fastest = momentum_drift(clamp, j)
            label = "none (100)" if clamp is None else f"{clamp:g}"
            print(f"clamp {label:>10} rad/s, {name} driven: largest |Δp| {drift:.3f} N·s, fastest joint {fastest:.1f} rad/s")


def replay_main(clamp: str, overrides: list[str]) -> None:
    from a1_softmix import evaluate

    value = None if clamp == "none" else float(clamp)
    Actuator.pybullet_clamp = property(lambda self: value)  # this process only
    sys.argv = ["evaluate", f"--config-path={CONF}", *overrides]
    evaluate.main()


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("momentum")
    r = sub.add_parser("replay")
    r.add_argument("--clamp", required=True, help="rad/s, or none for PyBullet's default")
    r.add_argument("overrides", nargs="*")
    a = ap.parse_args(argv)
    if a.cmd == "momentum":
        momentum_main()
    else:
        replay_main(a.clamp, a.overrides)


if __name__ == "__main__":
    main()
