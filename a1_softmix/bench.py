"""Throughput benchmark: ``python -m a1_softmix.bench [hydra overrides]`` (``make bench``).

Measured in one run, so the ratios compare like with like on the same machine state:
  bare     the PyBullet calls (torques, resets) of the pool1 case's robots, recorded from one
           process (which the pool equals bit for bit) and replayed on fresh worlds with
           nothing else (a1_softmix/replay.py): the recorded trajectory again
           (``bare_replay_max_q_diff`` 0), so pool_over_bare is the cost of everything around
           the physics (stack, task, observations, base and contact reads, the pool);
           ``bare_train_like_flat`` replays the flat train-like case the same way: the physics
           floor of a training (bare_physics_minutes_flat), and ``train_like_pool2_over_bare``
           is that case on 2 workers over its 1-process replay (2 at perfect scaling, no overhead);
  standing the earlier bare loop: Python PD holding the standing pose, for comparison with
           bench.json files before the replay (``moving_over_standing``: the small-action
           replay over it);
  pool1/2  the full env (stack, task, observations) in 1 and 2 worker processes,
           on flat and on uneven ground, with small random actions U(-0.2, 0.2);
  ideal    pool1 again under actuator=ideal (the pre-motor-model physics): the cost of the
           default actuator model is actuator_over_ideal;
  train    2 workers with the actions training samples late in a run: a clipped Gaussian at
           std 1.5 around a standing policy (mean 0), on both terrains: their ratio
           scales the paper iteration to uneven ground;
  paper    real PPO iterations at paper scale (256 robots x 24 steps, the initial policy),
           split into collection and learning, and the memory of that process tree: the
           predicted paper run (paper_run_minutes_<terrain>);
  mpc      the convex MPC: solve time per robot (median, p99) and control steps/s;
  check    the prediction checked: a real velocity/proposed training of
           ``bench.check_iterations`` iterations per terrain at paper scale (256 robots,
           env.num_workers of the config), whose own summary.json gives its s_per_it; and
           the same on flat ground in MuJoCo (check_flat_mujoco_*);
  mujoco   the train-like flat case and the standing loop in MuJoCo (env.sim.engine=mujoco),
           beside PyBullet's in the same round: mujoco_over_pybullet_*.
The throughput cases run in ``bench.repeats`` interleaved rounds (medians; ratios per round).
Writes results/bench.json (or bench.out=PATH). Run it on an otherwise idle machine.
"""

from __future__ import annotations

import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import psutil
import torch

from a1_softmix import cli, replay, robot
from a1_softmix.config import batch_spec, compose_config, validate
from a1_softmix.envs.batch import buffer_spec, make_worlds
from a1_softmix.envs.pool import RobotPool
from a1_softmix.envs.vecenv import A1VecEnv
from a1_softmix.sim.actuator import Actuator

# robots: one worker's share of a paper run (256 robots / 2 workers), so the fixed per-step
# costs of the pool weigh as much as in training.
DEFAULTS = {"robots": 128, "steps": 60, "repeats": 3, "check_iterations": 50, "paper_envs": 256, "paper_iterations": 3, "mpc_robots": 4,
            "mpc_seconds": 2.0, "out": "results/bench.json"}


def summarise_rounds(rounds: list[dict], ratios: dict) -> dict:
    """Medians over repeated rounds: each rate's median, and each ratio (name: (numerator,
    denominator)) as the median of its per-round ratios, with their [min, max] in ratio_spread."""
    out: dict = {name: float(np.median([rd[name] for rd in rounds])) for name in rounds[0]}
    per_round = {k: [rd[a] / rd[b] for rd in rounds] for k, (a, b) in ratios.items()}
    out.update({k: float(np.median(v)) for k, v in per_round.items()})
    out["ratio_spread"] = {k: [round(min(v), 3), round(max(v), 3)] for k, v in per_round.items()}
    return out


def predict_paper_run(m: dict, iterations: int) -> dict:
    """A paper run's seconds per iteration and minutes per terrain: the measured PPO iteration
    (collect_s_per_iter + learn_s_per_iter, flat ground), its collection divided by
    train_like_uneven_over_flat on uneven ground; and check_<terrain>_over_predicted
    (> 1: the real run was slower) where check_<terrain>_s_per_it was measured."""
    out = {}
    for terrain in ("flat", "uneven"):
        slow = 1.0 if terrain == "flat" else 1.0 / m["train_like_uneven_over_flat"]
        it = m["collect_s_per_iter"] * slow + m["learn_s_per_iter"]
        out[f"predicted_{terrain}_s_per_it"] = it
        out[f"paper_run_minutes_{terrain}"] = it * iterations / 60.0
        if f"check_{terrain}_s_per_it" in m:
            out[f"check_{terrain}_over_predicted"] = m[f"check_{terrain}_s_per_it"] / it
    return out


def compose_cfg(*overrides: str):
    cfg = compose_config(["+task=velocity", *overrides])
    validate(cfg)
    return cfg


def standing_loop(cfg, n: int, steps: int) -> float:
    """Robot substeps/s of read joints -> PD to the standing pose -> torque -> step, through
    the World protocol of ``env.sim.engine``."""
    spec = batch_spec(cfg, n, 0)
    worlds = make_worlds(spec, 0, n, Actuator(spec.actuator))  # the env's clamp and rotors
    kp, kd = 55.0, 2.0
    try:
        for w, sl in worlds:
            k = sl.stop - sl.start
            w.reset_robots(np.arange(k), np.c_[w.spawn, np.full(k, robot.STANDING_HEIGHT)],
                           np.tile([0.0, 0.0, 0.0, 1.0], (k, 1)), np.tile(robot.DEFAULT_JOINT_POS, (k, 1)))
        q, dq = np.zeros((n, 12)), np.zeros((n, 12))
        t0 = time.perf_counter()
        for _ in range(steps * spec.sim.decimation):
            for w, sl in worlds:
                w.read_joints(q[sl], dq[sl])
                tau = np.clip(kp * (robot.DEFAULT_JOINT_POS - q[sl]) - kd * dq[sl], -robot.TORQUE_LIMITS,
                              robot.TORQUE_LIMITS)
                w.apply_torques(tau)
                w.step()
        return n * steps * spec.sim.decimation / (time.perf_counter() - t0)
    finally:
        for w, _ in worlds:
            w.close()


TRAIN_LIKE_STD = 1.5  # action std of late paper-scale trainings (results/STATUS.md: 1.4-2.0)


def small_actions(rng, shape):
    return rng.uniform(-0.2, 0.2, shape)


def train_like_actions(rng, shape):
    """PPO's exploration around a standing policy: N(0, 1.5²), clipped to the action box."""
    return np.clip(rng.normal(0.0, TRAIN_LIKE_STD, shape), -1.0, 1.0)


def bench_actions(spec, steps: int, sample) -> np.ndarray:
    """(steps, n, A) float32 actions from ``sample``, the same for every case that asks."""
    shape, _ = buffer_spec(spec)["action"]
    return sample(np.random.default_rng(0), (steps, *shape)).astype(np.float32)


def pool_rate(cfg, n: int, steps: int, workers: int, sample=small_actions) -> float:
    """Robot substeps/s of the full env with ``workers`` processes and actions from ``sample``."""
    spec = batch_spec(cfg, n, 0)
    actions = bench_actions(spec, steps, sample)
    pool = RobotPool(spec, workers)
    try:
        pool.reset()
        t0 = time.perf_counter()
        for a in actions:
            pool.buffers["action"][:] = a
            pool.step()
        return n * steps * spec.sim.decimation / (time.perf_counter() - t0)
    finally:
        pool.close()


def _tree_memory_mb(pid: int) -> tuple[float, float]:
    """(sum of RSS, sum of PSS) [MB] of a process and its children."""
    procs = [psutil.Process(pid), *psutil.Process(pid).children(recursive=True)]
    rss = sum(p.memory_info().rss for p in procs)
    try:
        pss = sum(p.memory_full_info().pss for p in procs)
    except (psutil.AccessDenied, AttributeError):
        pss = rss
    return rss / 2**20, pss / 2**20


def paper_iteration(cfg, n: int, iterations: int) -> dict:
    """Collection and learning time of PPO iterations at paper scale (first is warm-up)."""
    from a1_softmix.runner import Runner
    from a1_softmix.train import rsl_rl_config

    torch.set_num_threads(cfg.train.torch_threads)
    env = A1VecEnv(batch_spec(cfg, n, 0), cfg.env.num_workers)
    try:
        runner = Runner(env, rsl_rl_config(cfg), None, "cpu")
        alg = runner.alg
        obs = env.get_observations()
        collect, learn = [], []
        peak = (0.0, 0.0)
        for _ in range(iterations):
            t0 = time.perf_counter()
            with torch.inference_mode():
                for _ in range(cfg.train.num_steps_per_env):
                    obs, rew, dones, extras = env.step(alg.act(obs))
                    alg.process_env_step(obs, rew, dones, extras)
                alg.compute_returns(obs)
            t1 = time.perf_counter()
            alg.update()  # Runner wraps it to use train.torch_threads
            t2 = time.perf_counter()
            collect.append(t1 - t0)
            learn.append(t2 - t1)
            peak = max(peak, _tree_memory_mb(os.getpid()))
    finally:
        env.close()
    c, lr = float(np.median(collect[1:] or collect)), float(np.median(learn[1:] or learn))
    return {"collect_s_per_iter": c, "learn_s_per_iter": lr, "peak_rss_mb_256": peak[0], "peak_pss_mb_256": peak[1]}


def mpc_rate(n: int, seconds: float) -> dict:
    """MPC solve time per robot and robot control steps/s, in process, flat ground."""
    from a1_softmix.envs.batch import RobotBatch, allocate

    cfg = compose_cfg("controller=mpc")
    spec = batch_spec(cfg, n, 0)
    buf = allocate(spec)
    batch = RobotBatch(spec, 0, n, buf)
    try:
        batch.reset_all()
        steps = int(seconds / (spec.sim.dt * spec.sim.decimation))
        t0 = time.perf_counter()
        for _ in range(steps):
            batch.step()
        wall = time.perf_counter() - t0
        mpc = batch.stack.members["mpc"]
        times = np.asarray(mpc.solve_times, dtype=float) * 1e3
        times = times[np.isfinite(times) & (times > 0)]  # a ring buffer may hold unused slots
    finally:
        batch.close()
    return {"mpc_solve_ms_median": float(np.median(times)), "mpc_solve_ms_p99": float(np.percentile(times, 99)),
            "mpc_control_steps_per_s": n * steps * spec.sim.decimation / wall,
            "mpc_fell": int(buf["terminated"].sum())}


def check_run(terrain: str, iterations: int, overrides: list[str], tag: str | None = None) -> dict:
    """s_per_it of a real training of ``iterations`` iterations (velocity, proposed, paper
    scale), from the summary.json the run writes itself; run in a fresh directory."""
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory(prefix="bench_check_") as tmp:
        cmd = [sys.executable, "-m", "a1_softmix.train", "+task=velocity", f"terrain={terrain}", "resume=false",
               f"train.max_iterations={iterations}", f"train.save_interval={iterations}",
               f"hydra.run.dir={tmp}", *overrides]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL)
        speed = json.loads((Path(tmp) / "summary.json").read_text())["speed"]
    tag = tag or terrain
    return {f"check_{tag}_s_per_it": speed["s_per_it"], f"check_{tag}_collect_s_per_it": speed["collect_s_per_it"],
            f"check_{tag}_learn_s_per_it": speed["learn_s_per_it"],
            f"check_{tag}_minutes_2000_it": speed["s_per_it"] * 2000 / 60.0}


def usage() -> str:
    """--help: this module's docstring and the bench.* options with their defaults."""
    return __doc__ + "\nOptions (bench.<key>=<value>, beside any Hydra override of conf/):\n" + "\n".join(
        f"  bench.{k}={v}" for k, v in DEFAULTS.items())


def main(argv: list[str]) -> dict:
    if {"-h", "--help"} & set(argv):
        print(usage())
        return {}
    opts = dict(DEFAULTS)
    overrides = []
    for a in argv:
        if "=" not in a:  # Hydra would fail later with a parser traceback
            raise cli.ConfigError(f"{a}: not an override; give key=value (bench.<key> or a conf/ key), or --help")
        k, _, v = a.partition("=")
        if k.startswith("bench."):
            key = k[len("bench."):]
            if key not in opts:
                raise cli.ConfigError(f"{k}: unknown; allowed: {', '.join('bench.' + o for o in opts)}")
            try:
                opts[key] = type(opts[key])(v)
            except ValueError:
                raise cli.ConfigError(f"{k}={v}: must be a {type(opts[key]).__name__}") from None
        else:
            overrides.append(a)
    cli.check_group_overrides(overrides)
    flat = compose_cfg(*overrides)
    uneven = compose_cfg("terrain=uneven", *overrides)
    ideal = compose_cfg("actuator=ideal", *overrides)
    # the second engine, on the same config (the bare replay records PyBullet calls: no MuJoCo case)
    mujoco = compose_cfg("env.sim.engine=mujoco", *[o for o in overrides if not o.startswith("env.sim.engine=")])
    n, steps = opts["robots"], opts["steps"]
    # Throughput cases, run ``repeats`` times in interleaved rounds: this VM's speed drifts by
    # up to 1.7x between minutes, so each ratio is taken within a round, and every figure
    # is the median over rounds (the spread of the ratios goes into ratio_spread).
    spec = batch_spec(flat, n, 0)
    recordings = {name: replay.record(spec, bench_actions(spec, steps, sample))  # once, untimed
                  for name, sample in (("small", small_actions), ("train_like", train_like_actions))}
    q_diff = []

    def bare(name):
        rate, diff = replay.replay(recordings[name])
        q_diff.append(diff)
        return rate

    rates = {
        "bare_substeps_per_s": lambda: bare("small"),
        "bare_train_like_flat_substeps_per_s": lambda: bare("train_like"),
        "bare_standing_substeps_per_s": lambda: standing_loop(flat, n, steps),
        "pool1_substeps_per_s": lambda: pool_rate(flat, n, steps, 1),
        "pool2_substeps_per_s": lambda: pool_rate(flat, n, steps, 2),
        "pool2_uneven_substeps_per_s": lambda: pool_rate(uneven, n, steps, 2),
        "pool1_ideal_substeps_per_s": lambda: pool_rate(ideal, n, steps, 1),
        "train_like_flat_substeps_per_s": lambda: pool_rate(flat, n, steps, 2, train_like_actions),
        "train_like_uneven_substeps_per_s": lambda: pool_rate(uneven, n, steps, 2, train_like_actions),
        "train_like_flat_mujoco_substeps_per_s": lambda: pool_rate(mujoco, n, steps, 2, train_like_actions),
        "standing_mujoco_substeps_per_s": lambda: standing_loop(mujoco, n, steps),
    }
    ratios = {
        "pool_over_bare": ("pool1_substeps_per_s", "bare_substeps_per_s"),
        "train_like_pool2_over_bare": ("train_like_flat_substeps_per_s", "bare_train_like_flat_substeps_per_s"),
        "moving_over_standing": ("bare_substeps_per_s", "bare_standing_substeps_per_s"),
        "scaling_2_over_1": ("pool2_substeps_per_s", "pool1_substeps_per_s"),
        "uneven_over_flat": ("pool2_uneven_substeps_per_s", "pool2_substeps_per_s"),
        "actuator_over_ideal": ("pool1_substeps_per_s", "pool1_ideal_substeps_per_s"),
        "train_like_uneven_over_flat": ("train_like_uneven_substeps_per_s", "train_like_flat_substeps_per_s"),
        "mujoco_over_pybullet_train_like": ("train_like_flat_mujoco_substeps_per_s", "train_like_flat_substeps_per_s"),
        "mujoco_over_pybullet_standing": ("standing_mujoco_substeps_per_s", "bare_standing_substeps_per_s"),
    }
    rounds = []
    for r in range(opts["repeats"]):
        t0 = time.perf_counter()
        rounds.append({name: fn() for name, fn in rates.items()})
        print(f"[bench] throughput round {r + 1}/{opts['repeats']} done in {time.perf_counter() - t0:5.1f} s",
              file=sys.stderr)
    out: dict = summarise_rounds(rounds, ratios)
    out["bare_replay_max_q_diff"] = max(q_diff)  # 0.0: the replay is the pool's physics bit for bit
    stages = [
        ("paper", lambda: paper_iteration(flat, opts["paper_envs"], opts["paper_iterations"])),
        ("mpc", lambda: mpc_rate(opts["mpc_robots"], opts["mpc_seconds"])),
    ]
    if opts["check_iterations"] > 0:
        stages += [(f"check_{t}", lambda t=t: check_run(t, opts["check_iterations"], overrides))
                   for t in ("flat", "uneven")]
        stages += [("check_flat_mujoco", lambda: check_run("flat", opts["check_iterations"],
                                                         [*overrides, "env.sim.engine=mujoco"], tag="flat_mujoco"))]
    for name, fn in stages:
        t0 = time.perf_counter()
        out.update(fn())
        print(f"[bench] {name:<28s} done in {time.perf_counter() - t0:5.1f} s", file=sys.stderr)
    # A paper run's time per terrain: the real PPO iteration measured at paper scale (flat,
    # the initial policy), its collection scaled to uneven ground by the train-like ratio.
    out.update(predict_paper_run(out, flat.train.max_iterations))
    # A flat paper run's minutes if every core stepped the train-like case's own physics at the
    # bare replay's rate, with no pool, task, observation or learning at all: what the
    # physics itself costs at this step.
    substeps = flat.env.num_envs * flat.train.num_steps_per_env * flat.env.sim.decimation * flat.train.max_iterations
    out["bare_physics_minutes_flat"] = substeps / (out["bare_train_like_flat_substeps_per_s"]
                                                   * (os.cpu_count() or 1)) / 60.0
    out = {k: (round(v, 4) if isinstance(v, float) else v) for k, v in out.items()}
    out["targets"] = {"pool_over_bare": ">= 0.9", "scaling_2_over_1": ">= 1.8", "uneven_over_flat": ">= 0.5",
                      "actuator_over_ideal": ">= 0.95", "train_like_uneven_over_flat": ">= 0.67",
                      "paper_run_minutes_flat": "<= 35", "peak_rss_mb_256": "<= 2000",
                      "mpc_solve_ms_median": "<= 0.7", "bare_replay_max_q_diff": "== 0",
                      "mujoco_over_pybullet_train_like": ">= 3", "check_flat_mujoco_minutes_2000_it": "<= 35"}
    out["setup"] = {
        "command": "python -m a1_softmix.bench " + " ".join(argv), "commit": cli.git_commit(),
        "robots": n, "steps": steps, "robots_per_world": flat.env.sim.robots_per_world,
        "dt": flat.env.sim.dt, "decimation": flat.env.sim.decimation, "paper_envs": opts["paper_envs"],
        "cpu_count": os.cpu_count(), "machine": platform.machine(), "python": platform.python_version(),
        "torch_threads": flat.train.torch_threads, "actuator": flat.actuator.name,
        "train_like_action_std": TRAIN_LIKE_STD, "check_iterations": opts["check_iterations"],
        "repeats": opts["repeats"], "date": time.strftime("%Y-%m-%d %H:%M"),
        "load_avg_at_end": os.getloadavg()[0],
    }
    path = Path(opts["out"])
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2))
    width = max(len(k) for k in out)
    for k, v in out.items():
        if k not in ("targets", "setup", "ratio_spread"):
            print(f"{k:<{width}}  {v}")
    print(f"wrote {path}")
    return out


if __name__ == "__main__":
    try:
        main(sys.argv[1:])
    except cli.ConfigError as e:
        cli.die(str(e))
