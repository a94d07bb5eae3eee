"""Walk one A1 with the convex-MPC controller in a bare PyBullet world and report.

A stand-in for the project's sim: flat plane (lateral friction 10), or --uneven for a
±0.05 m heightfield on a 0.2 m grid; physics dt 0.005 s; torques clipped to 20/55/55 N·m.

    OMP_NUM_THREADS=1 python experiments/mpc_walk_check.py --vx 1.6 --seconds 4
"""

from __future__ import annotations

import argparse

import numpy as np
import pybullet as pb
import pybullet_data

from a1_softmix import robot
from a1_softmix.control.mpc.controller import MPCController, matrix_to_rpy, quat_to_matrix
from a1_softmix.sim.state import RobotState

JOINTS = [1, 3, 4, 6, 8, 9, 11, 13, 14, 16, 18, 19]
TOES = [5, 10, 15, 20]
DT = 0.005
DECIMATION = 4  # substeps per policy step (0.02 s)


def make_world(uneven: bool, seed: int) -> tuple[int, int]:
    cid = pb.connect(pb.DIRECT)
    pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=cid)
    pb.setGravity(0, 0, -robot.GRAVITY, physicsClientId=cid)
    pb.setTimeStep(DT, physicsClientId=cid)
    if uneven:
        rng = np.random.default_rng(seed)
        rows = 100  # 20 m × 20 m at 0.2 m
        h = rng.uniform(-0.05, 0.05, rows * rows)
        shape = pb.createCollisionShape(
            pb.GEOM_HEIGHTFIELD, meshScale=[0.2, 0.2, 1.0], heightfieldData=h.tolist(),
            numHeightfieldRows=rows, numHeightfieldColumns=rows, physicsClientId=cid,
        )
        ground = pb.createMultiBody(0, shape, physicsClientId=cid)
        pb.resetBasePositionAndOrientation(ground, [0, 0, 0], [0, 0, 0, 1], physicsClientId=cid)
    else:
        ground = pb.loadURDF("plane.urdf", physicsClientId=cid)
    pb.changeDynamics(ground, -1, lateralFriction=10.0, restitution=0.0, physicsClientId=cid)
    start_z = robot.STANDING_HEIGHT + (0.06 if uneven else 0.0)
    body = pb.loadURDF(robot.URDF, [0, 0, start_z], physicsClientId=cid)
    for j, a in zip(JOINTS, robot.DEFAULT_JOINT_POS):
        pb.resetJointState(body, j, a, physicsClientId=cid)
    pb.setJointMotorControlArray(
        body, JOINTS, pb.VELOCITY_CONTROL, forces=[0.0] * 12, physicsClientId=cid
    )
    return cid, body


def read_state(cid: int, body: int, state: RobotState) -> None:
    """Fill ``state`` (n = 1) from the simulator, in place."""
    pos, quat = pb.getBasePositionAndOrientation(body, physicsClientId=cid)
    lin, ang = pb.getBaseVelocity(body, physicsClientId=cid)
    js = pb.getJointStates(body, JOINTS, physicsClientId=cid)
    state.base_pos[0], state.base_quat[0] = pos, quat
    state.base_lin_vel[0], state.base_ang_vel[0] = lin, ang
    state.q[0] = [s[0] for s in js]
    state.dq[0] = [s[1] for s in js]
    state.foot_force[0] = 0.0
    for c in pb.getContactPoints(bodyA=body, physicsClientId=cid):
        if c[3] in TOES:  # normal on B (the ground) points towards A (the robot)
            n, fn = np.array(c[7]), c[9]
            f = fn * n + c[10] * np.array(c[11]) + c[12] * np.array(c[13])
            state.foot_force[0, TOES.index(c[3])] += f


def run(args) -> dict[str, float]:
    cid, body = make_world(args.uneven, args.seed)
    ctrl = MPCController(1, MPCController.Params(solve_every=args.solve_every), DT)
    state = RobotState.zeros(1)
    state.command[0] = (args.vx, args.vy, args.wz)
    read_state(cid, body, state)
    ctrl.reset(np.array([0]), state)
    steps = int(args.seconds / DT)
    vel, fell = [], False
    for k in range(steps):
        if k % DECIMATION == 0:
            ctrl.process(np.zeros((1, 0)), state)
        tau = np.clip(ctrl.output(state)[0], -robot.TORQUE_LIMITS, robot.TORQUE_LIMITS)
        pb.setJointMotorControlArray(
            body, JOINTS, pb.TORQUE_CONTROL, forces=tau.tolist(), physicsClientId=cid
        )
        pb.stepSimulation(physicsClientId=cid)
        state.time[0] += DT
        read_state(cid, body, state)
        R = quat_to_matrix(state.base_quat)
        rpy = matrix_to_rpy(R)[0]
        if state.base_pos[0, 2] < 0.12 or abs(rpy[0]) > 1 or abs(rpy[1]) > 1:
            fell = True
            break
        if state.time[0] >= args.settle:  # body-frame velocities after the start
            v_body = R[0].T @ state.base_lin_vel[0]
            vel.append((v_body[0], v_body[1], state.base_ang_vel[0, 2]))
    pb.disconnect(cid)
    v = np.array(vel) if vel else np.full((1, 3), np.nan)
    t = np.array(ctrl.solve_times) * 1e3
    return {
        "vx": v[:, 0].mean(), "vy": v[:, 1].mean(), "wz": v[:, 2].mean(), "fell": fell,
        "t_fell": state.time[0] if fell else None, "height": state.base_pos[0, 2],
        "solve_ms_median": np.median(t), "solve_ms_p99": np.percentile(t, 99),
        "fallbacks": ctrl.metrics()["mpc_qp_fallbacks"],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--vx", type=float, default=1.0)
    ap.add_argument("--vy", type=float, default=0.0)
    ap.add_argument("--wz", type=float, default=0.0)
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--settle", type=float, default=1.0, help="skip this start [s] in the means")
    ap.add_argument("--solve-every", type=int, default=2, help="substeps per MPC solve")
    ap.add_argument("--uneven", action="store_true")
    ap.add_argument("--seed", type=int, default=0)
    r = run(ap.parse_args())
    print(
        f"mean vx {r['vx']:.3f}  vy {r['vy']:.3f}  wz {r['wz']:.3f}  fell {r['fell']}"
        f" (t={r['t_fell']})  final height {r['height']:.3f} m  fallbacks {r['fallbacks']:.0f}\n"
        f"MPC solve (build + solve) per robot: median {r['solve_ms_median']:.3f} ms,"
        f" p99 {r['solve_ms_p99']:.3f} ms"
    )


if __name__ == "__main__":
    main()
