"""Evaluate a policy (or the MPC) on the fixed protocol; write metrics.json and CSVs.

``python -m a1_softmix.evaluate +task=velocity terrain=flat checkpoint=PATH``:
eval.num_envs robots x one episode each (20 s unless it ends early), deterministic
actions, commands drawn per robot from eval.seed (independent of training's seed),
the terrain's fixed seed. With no checkpoint, a trainable controller uses the
exported policy of its training run (same scale, task, terrain, controller, seed).
Outputs (Hydra run dir .../eval/<ablation>[_cmd...]): metrics.json, episodes.csv,
traces.csv (per robot and step: weights, foot contacts, body velocity, air time).
"""

from __future__ import annotations

import hashlib
import json
import time
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import OmegaConf

from a1_softmix import cli, robot, sanity
from a1_softmix.config import OLD_SETUP, EvalConfig, batch_spec, register_configs, validate
from a1_softmix.control.stack import ControllerStack
from a1_softmix.envs.pool import RobotPool
from a1_softmix.errors import ConfigError
from a1_softmix.metrics import air_times, first_episode_mask, rmse, running_air_time
from a1_softmix.observations import OBS_DIM
from a1_softmix.policy import load_policy
from a1_softmix.training_log import progress_bar
from a1_softmix.sim.actuator import Actuator

register_configs()
DEFAULT_EVAL_SEED = EvalConfig.seed  # conf/eval/default.yaml's seed


def _eval_tag(ablation, command, seed=None) -> str:
    """Evaluation directory name: <ablation>[_cmd<vx>_<vy>_<wz>][_seed<eval seed>], the seed
    only when it is not the protocol's default, so evaluations under other seeds (the MPC's
    confidence interval) sit beside the default one instead of replacing it."""
    tag = str(ablation)
    if command is not None and str(command) not in ("None", "null"):
        vals = list(command) if not isinstance(command, str) else command.strip("[]").split(",")
        tag += "_cmd" + "_".join(f"{float(v):g}" for v in vals)
    if seed is not None and int(seed) != DEFAULT_EVAL_SEED:
        tag += f"_seed{int(seed)}"
    return tag


if not OmegaConf.has_resolver("a1.eval_tag"):
    OmegaConf.register_new_resolver("a1.eval_tag", _eval_tag)


def overrides_from_checkpoint(argv: list[str]) -> list[str]:
    """With ``checkpoint=PATH`` and no task, take task/terrain/controller from the training
    config saved beside the checkpoint (config.yaml or .hydra/config.yaml)."""
    given = {a.split("=", 1)[0].lstrip("+~"): a.split("=", 1)[1] for a in argv if "=" in a}
    if "checkpoint" not in given or "task" in given or "experiment" in given:
        return argv
    ckpt = Path(given["checkpoint"])
    for cand in (ckpt.parent / "config.yaml", ckpt.parent / ".hydra" / "config.yaml"):
        if cand.is_file():
            saved = OmegaConf.load(cand)
            extra = [f"+task={saved.task.name}"]
            extra += [f"{g}={saved[g].name}" for g in ("terrain", "controller") if g not in given]
            return [*argv, *extra, *_physics_of(saved, given)]
    raise ConfigError(f"checkpoint={ckpt}: no config.yaml beside it to read the task from; add +task=velocity or +task=dash")


def _physics_of(saved, given: dict) -> list[str]:
    """Overrides that evaluate a policy on the physics it was trained on (motors, step,
    friction model), unless the command line sets them. A config from before these were
    recorded trained on the old physics (config.OLD_SETUP)."""
    sim = saved.get("env", {}).get("sim", {})
    actuator = saved.get("actuator", {}).get("name") if "actuator" in saved else None
    values = {
        "actuator": actuator or OLD_SETUP["actuator"],
        "actuator.armature": saved.get("actuator", {}).get("armature", 0.0) if actuator else 0.0,
        "env.sim.dt": sim.get("dt", OLD_SETUP["env.sim.dt"]),
        "env.sim.decimation": sim.get("decimation", OLD_SETUP["env.sim.decimation"]),
        # every run before the key existed used PyBullet's cone, with or without an actuator
        "env.sim.cone_friction": sim.get("cone_friction", OLD_SETUP["env.sim.cone_friction"]),
    }
    if "actuator" in given:  # another motor model named on the command line: its own rotors
        values.pop("actuator.armature")
    return [f"{k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in values.items() if k not in given]


def fingerprint(cfg, ckpt: Path | None) -> str:
    """Hash of everything an evaluation's numbers depend on (config and policy file)."""
    parts = {k: OmegaConf.to_container(cfg[k], resolve=True)
             for k in ("task", "terrain", "controller", "actuator", "env")}
    parts["eval"] = {k: v for k, v in OmegaConf.to_container(cfg.eval, resolve=True).items() if k != "redo"}
    parts["ablation"] = cfg.ablation
    if ckpt is not None:
        parts["checkpoint"] = hashlib.sha1(ckpt.read_bytes()).hexdigest()
    return hashlib.sha1(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]


def default_checkpoint(cfg) -> Path:
    return Path("runs") / cfg.scale / cfg.run_name / f"seed{cfg.seed}" / "policy.pt"


def run_protocol(cfg, policy, out_dir: Path) -> dict:
    """Roll out every robot for one episode; return the metrics and write the CSVs."""
    task = OmegaConf.to_object(cfg.task)
    if cfg.eval.command is not None:  # one fixed command for every robot
        task.commands = {k: [float(v), float(v)] for k, v in zip(("vx", "vy", "wz"), cfg.eval.command)}
    if cfg.eval.episode_s is not None:
        task.episode_s = float(cfg.eval.episode_s)
    spec = batch_spec(cfg, cfg.eval.num_envs, cfg.eval.seed, cfg.ablation)
    spec.task = task
    spec.sanity = True
    n = spec.num_total
    weight_names = list(ControllerStack(spec.controller, 1, spec.sim.dt, cfg.ablation).weights())
    dt = spec.sim.dt * spec.sim.decimation
    T = int(round(task.episode_s / dt))
    pool = RobotPool(spec, min(cfg.eval.num_workers, n), cfg.env.worker_timeout_s)
    b = pool.buffers
    rec = {k: [] for k in ("reward", "done", "terminated", "lin", "ang", "contact", "weights", "sanity")}
    t0 = time.time()
    try:
        pool.reset()
        cmd = b["command"].copy()
        for _ in progress_bar(iterable=range(T), desc="evaluate", unit="step"):
            if policy is not None:
                b["action"][:] = policy(b["obs"])
            pool.step()
            rec["reward"].append(b["reward"].copy())
            rec["terminated"].append(b["terminated"].copy())
            rec["done"].append(b["terminated"] | b["timed_out"])
            rec["lin"].append(b["lin_vel_b"].copy())
            rec["ang"].append(b["ang_vel_b"].copy())
            rec["contact"].append(b["contact"].copy())
            rec["weights"].append(b["weights"][:, : len(weight_names)].copy())
            rec["sanity"].append(b["sanity"].copy())
        ctrl = b["ctrl_metrics"].sum(axis=0)
        nonfinite = int(b["nonfinite"].sum())
    finally:
        pool.close()
    wall = time.time() - t0
    R = {k: np.asarray(v) for k, v in rec.items()}
    valid = first_episode_mask(R["done"])  # (T, n)
    ret = (R["reward"] * valid).sum(axis=0)
    fell = (R["terminated"] & valid).any(axis=0)
    length = valid.sum(axis=0) * dt
    v_err = R["lin"][..., :2] - cmd[None, :, :2]
    w_err = R["ang"][..., 2] - cmd[None, :, 2]
    air = air_times(R["contact"], dt, valid)
    metrics = {
        "mean_return": float(ret.mean()),
        "return_std": float(ret.std()),
        "fall_rate": float(fell.mean()),
        "vx_rmse": rmse(v_err[..., 0], valid),
        "vy_rmse": rmse(v_err[..., 1], valid),
        "wz_rmse": rmse(w_err, valid),
        "mean_vx": float(R["lin"][..., 0][valid].mean()),
        "mean_air_time": float(np.mean(air)) if air else None,  # no flight ended: undefined, not 0 s
        "num_episodes": int(n),
        "episode_s": float(task.episode_s),
        "nonfinite_resets": nonfinite,
        "wall_s": round(wall, 1),
    }
    motors = Actuator(spec.actuator)
    metrics["actuator"] = motors.summary()
    metrics.update(sanity.summarize(R["sanity"], valid, dt, float(motors.peak_power.sum()), motors.velocity_limit))
    stack = ControllerStack(spec.controller, 1, spec.sim.dt, cfg.ablation)
    for j, name in enumerate(stack.metrics()):
        metrics[name] = float(ctrl[j])
    for j, name in enumerate(weight_names):
        metrics[f"mean_w_{name}"] = float(R["weights"][..., j][valid].mean())

    episodes = pd.DataFrame({
        "robot": np.arange(n), "cmd_vx": cmd[:, 0], "cmd_vy": cmd[:, 1], "cmd_wz": cmd[:, 2],
        "return": ret, "length_s": length, "fell": fell,
        "mean_vx": [R["lin"][valid[:, i], i, 0].mean() for i in range(n)],
        "vx_rmse": [rmse(v_err[:, i, 0], valid[:, i]) for i in range(n)],
    })
    episodes.to_csv(out_dir / "episodes.csv", index=False)
    if cfg.eval.traces:
        t_idx, r_idx = np.nonzero(valid)
        tr = {"robot": r_idx, "step": t_idx, "t_s": (t_idx + 1) * dt}
        for j, name in enumerate(weight_names):
            tr[f"w_{name}"] = R["weights"][t_idx, r_idx, j]
        for f, leg in enumerate(robot.LEGS):
            tr[f"contact_{leg}"] = R["contact"][t_idx, r_idx, f].astype(int)
        flight = running_air_time(R["contact"], dt)
        for f, leg in enumerate(robot.LEGS):
            tr[f"air_time_{leg}"] = flight[t_idx, r_idx, f]
        for j, c in enumerate(("vx", "vy", "vz")):
            tr[c] = R["lin"][t_idx, r_idx, j]
        tr["wz"] = R["ang"][t_idx, r_idx, 2]
        pd.DataFrame(tr).to_csv(out_dir / "traces.csv", index=False, float_format="%.5g")
    return metrics


@hydra.main(config_path="../conf", config_name="evaluate", version_base="1.3")
@cli.one_line_errors
def main(cfg) -> dict:
    validate(cfg, num_envs=cfg.eval.num_envs)
    out_dir = Path(HydraConfig.get().runtime.output_dir)
    stack = ControllerStack(cfg.controller, 1, cfg.env.sim.dt, cfg.ablation)
    policy, ckpt = None, None
    if stack.action_dim > 0:
        ckpt = Path(cfg.checkpoint) if cfg.checkpoint else default_checkpoint(cfg)
        actor_cfg = OmegaConf.to_container(cfg.train.actor, resolve=True)
        policy = load_policy(ckpt, OBS_DIM, stack.action_dim, actor_cfg)
    done = out_dir / "metrics.json"
    key = fingerprint(cfg, ckpt)
    if done.exists() and not cfg.eval.redo and json.loads(done.read_text()).get("fingerprint") == key:
        print(f"already evaluated: {done} (eval.redo=true to run again)")
        return json.loads(done.read_text())
    torch.set_num_threads(1)
    metrics = run_protocol(cfg, policy, out_dir)
    metrics.update({
        "task": cfg.task.name, "terrain": cfg.terrain.name, "controller": cfg.controller.name,
        "ablation": cfg.ablation, "checkpoint": str(ckpt) if ckpt else None,
        "eval_seed": cfg.eval.seed, "command": list(cfg.eval.command) if cfg.eval.command else None,
        "commit": cli.git_commit(), "fingerprint": key,
    })
    (out_dir / "metrics.json").write_text(json.dumps(metrics, indent=2))
    print(json.dumps({k: metrics[k] for k in ("mean_return", "fall_rate", "vx_rmse", "mean_vx", "real_speed_m_s",
                                              "sanity_violations")}))
    print(f"wrote {out_dir / 'metrics.json'}")
    return metrics


if __name__ == "__main__":
    import sys

    try:
        sys.argv[1:] = overrides_from_checkpoint(sys.argv[1:])
        cli.entry(main)()
    except ConfigError as e:
        cli.die(str(e))
