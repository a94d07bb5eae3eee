"""Probe: does the convex MPC walk in the project's own RobotBatch, and how do its robots fall?

Answer recorded in results/probes/README.md, "Why the MPC falls on uneven ground" (its fast
trot asks for joint speeds above the A1's 21 rad/s), and in every MPC evaluation of results/.

Uses the same config, terrain, reset and physics as ``a1_softmix.evaluate`` (one
in-process batch, no pool), and prints per robot: command, mean body vx, fell (time),
fallbacks, and for fallen robots the last moments (height above the true ground,
roll/pitch, scheduled vs. measured foot contact). Ends with how many robots had a toe
pulled down under the heightfield (ground force z < -10 N) and the MPC solve times.

    OMP_NUM_THREADS=1 python -m experiments.probes.mpc_walk_check --terrain uneven --n 8
    OMP_NUM_THREADS=1 python -m experiments.probes.mpc_walk_check --command 1.6 0 0 --seconds 6
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from omegaconf import OmegaConf


from a1_softmix.config import batch_spec, compose_config, fixed_command
from a1_softmix.control.mpc.controller import MPCController, matrix_to_rpy, quat_to_matrix
from a1_softmix.envs.batch import RobotBatch, allocate
from a1_softmix.rotations import rotate_inverse
from a1_softmix.sim import terrain as terrain_mod
from a1_softmix.sim.world import spacing_extent



_SURFACE: dict = {}


def ground_height(cfg, spec, xy: np.ndarray) -> np.ndarray:
    """(k,) true surface height at xy (k, 2) [m]: bilinear in the built heightfield
    grid (a diagnostic; Bullet's triangles differ from it by a few mm on a cell)."""
    if not spec.terrain.uneven:
        return np.zeros(len(xy))
    half = 0.5 * spacing_extent(spec.num_total, spec.sim.spacing) + spec.terrain.margin
    key = (spec.terrain.seed, half)
    if key not in _SURFACE:
        _SURFACE[key] = np.maximum(terrain_mod.surface_heights(spec.terrain, half), 0.0)
    h = _SURFACE[key]
    n = h.shape[0]
    # Bullet puts heightfield row r at y and column c at x, centred on the origin.
    g = np.clip(xy / spec.terrain.grid + (n - 1) / 2, 0, n - 1.001)
    i0 = np.floor(g).astype(int)
    f = g - i0
    c, r = i0[:, 0], i0[:, 1]
    fx, fy = f[:, 0], f[:, 1]
    return ((1 - fx) * (1 - fy) * h[r, c] + fx * (1 - fy) * h[r, c + 1]
            + (1 - fx) * fy * h[r + 1, c] + fx * fy * h[r + 1, c + 1])


def run(args) -> None:
    overrides = ["+task=velocity", "controller=mpc", f"terrain={args.terrain}"]
    overrides += [f"controller.members.mpc.{kv}" for kv in args.set]
    cfg = compose_config(overrides, "evaluate")
    spec = batch_spec(cfg, args.n, args.seed)
    task = OmegaConf.to_object(cfg.task)
    task.episode_s = args.seconds
    if args.command:
        task.commands = fixed_command(args.command)
    spec.task = task
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, args.n, buf)
    ctrl: MPCController = batch.stack.members["mpc"]
    batch.reset_all()
    cmd = buf["command"].copy()
    n, T = args.n, int(round(args.seconds / batch.policy_dt))
    alive = np.ones(n, bool)
    t_fell = np.full(n, np.nan)
    vx, hist = [], []
    t0 = time.time()
    for k in range(T):
        batch.step()
        st = batch.state
        rpy = matrix_to_rpy(quat_to_matrix(st.base_quat))
        feet = ctrl._kinematics(st)["feet"]
        g = ground_height(cfg, spec, st.base_pos[:, :2])
        hist.append(dict(
            z=st.base_pos[:, 2] - g, rp=rpy[:, :2].copy(), sched=ctrl.gait.contact().copy(),
            meas=st.foot_contact.copy(), feet_z=feet[..., 2].copy(),
            fb=ctrl.fallbacks, landing=ctrl.landing.copy(), loaded=ctrl.loaded.copy(),
            ffz=st.foot_force[..., 2].copy(), feet=feet.copy(), prog=ctrl.gait.swing_progress().copy(),
            ground_feet=ground_height(cfg, spec, feet[..., :2].reshape(-1, 2)).reshape(n, 4),
        ))
        v = rotate_inverse(st.base_quat, st.base_lin_vel)[:, 0]
        vx.append(np.where(alive, v, np.nan))
        fell = buf["terminated"] & alive
        t_fell[fell] = (k + 1) * batch.policy_dt
        alive &= ~buf["terminated"] & ~buf["timed_out"]
        if not alive.any():
            break
    wall = time.time() - t0
    batch.close()
    if args.dump:  # per policy step, for a closer look
        np.savez(args.dump, cmd=cmd, t_fell=t_fell, vx=np.array(vx),
                 **{k: np.array([h[k] for h in hist]) for k in hist[0]})
    vx = np.array(vx)
    settle = int(1.0 / batch.policy_dt)
    for i in range(n):
        mv = np.nanmean(vx[settle:, i]) if np.isfinite(vx[settle:, i]).any() else np.nan
        print(f"robot {i}: cmd {np.round(cmd[i], 2)}  mean vx {mv:.3f}  fell "
              f"{'at %.2f s' % t_fell[i] if np.isfinite(t_fell[i]) else 'no'}")
        if np.isfinite(t_fell[i]) and args.verbose:
            k_end = int(round(t_fell[i] / batch.policy_dt))
            for h in hist[max(0, k_end - 15):k_end]:
                print(f"   z {h['z'][i]:.3f} rp {np.round(h['rp'][i], 2)} sched "
                      f"{h['sched'][i].astype(int)} meas {h['meas'][i].astype(int)} "
                      f"feet_z {np.round(h['feet_z'][i], 3)} fb {h['fb']}")
    # A toe the ground pulls down has sunk through a heightfield triangle (its centre
    # below the face, so Bullet's contact normal flips): count such robots and steps.
    pulled = np.array([h["ffz"] for h in hist]).min(-1) < -10.0  # (T, n)
    print(f"toe pulled down: {pulled.any(0).sum()}/{n} robots, {pulled.sum()} robot-steps")
    t = ctrl.solve_times_valid() * 1e3
    print(f"falls {np.isfinite(t_fell).sum()}/{n}  fallbacks {ctrl.fallbacks}  wall {wall:.1f} s")
    print(f"MPC build+solve per robot: median {np.median(t):.3f} ms  p99 {np.percentile(t, 99):.3f} ms")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--terrain", default="flat")
    ap.add_argument("--n", type=int, default=4)
    ap.add_argument("--seed", type=int, default=12345, help="command/reset seed")
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--command", type=float, nargs=3, default=None)
    ap.add_argument("--set", nargs="*", default=[], help="MPC param overrides, key=value")
    ap.add_argument("-v", "--verbose", action="store_true")
    ap.add_argument("--dump", default=None, help="write the per-step history to this .npz")
    run(ap.parse_args())


if __name__ == "__main__":
    main()
