"""Evaluate a policy (or the MPC) on the fixed protocol; write metrics.json and CSVs.

``python -m a1_softmix.evaluate +task=velocity terrain=flat checkpoint=PATH``:
eval.num_envs robots x one episode each (20 s unless it ends early), deterministic
actions, commands drawn per robot from eval.seed (independent of training's seed),
the terrain's fixed seed. With no checkpoint, a trainable controller uses the
exported policy of its training run (same scale, task, terrain, controller, seed).
Outputs (runs/<scale>/<run>/seed<seed>/eval/<tag>, ``eval_tag``; ``hydra.run.dir=<dir>`` puts
them there instead, ``output_dir``): metrics.json, episodes.csv, traces.csv (per robot and
step: weights, foot contacts, body velocity, air time). The policy may be a policy.pt
(TorchScript), a model_<it>.pt (read as data) or a policy.onnx (onnxruntime).
"""

from __future__ import annotations

import hashlib
import json
import shlex
import time
from pathlib import Path

import hydra
import numpy as np
import pandas as pd
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import OmegaConf

from a1_softmix import cli, heads, physics_setup, robot, rundir, sanity
from a1_softmix.config import (CONF_DIR, arch_of, batch_spec, fixed_command, physics_of, physics_part, register_configs,
                               run_name, validate)
from a1_softmix.control.stack import stack_layout
from a1_softmix.envs.pool import RobotPool
from a1_softmix.envs.vecenv import count_nonfinite_actions
from a1_softmix.errors import ConfigError
from a1_softmix.metrics import air_times, first_episode_mask, rmse, running_air_time
from a1_softmix.observations import OBS_DIM
from a1_softmix.overrides import override_dict
from a1_softmix.policy import load_policy
from a1_softmix.training_log import progress_bar
from a1_softmix.sim.actuator import Actuator

register_configs()
# A controller with nothing trained (the MPC) has its runs under the tables' engine.
TABLES_ENGINE = {"env.sim.engine": physics_setup.LEGACY["env.sim.engine"]}


def protocol_eval(scale: str) -> dict:
    """The protocol's eval settings at ``scale``: conf/eval/default.yaml under conf/scale/<scale>.yaml."""
    base = OmegaConf.load(CONF_DIR / "eval" / "default.yaml")
    path = CONF_DIR / "scale" / f"{scale}.yaml"
    over = OmegaConf.load(path).get("eval", {}) if path.is_file() else {}
    return OmegaConf.to_container(OmegaConf.merge(base, over or {}), resolve=True)


def _trained(cfg, trained: dict | None) -> dict:
    """The values of physics_setup.EVAL_MAY_CHANGE the policy was trained under: ``trained``'s
    where it names them (the checkpoint's record), else the config's."""
    now = physics_setup.of_config(cfg)
    return {k: (trained or {}).get(k, now[k]) for k in physics_setup.EVAL_MAY_CHANGE}


def _arch(cfg, trained: dict | None) -> str:
    """The network part of the run's name (config.arch_part): the checkpoint's where it has a
    record (``trained["arch"]``), else the config's."""
    return (trained or {}).get("arch", arch_of(cfg))


def eval_tag(cfg, trained: dict | None = None, ckpt_suffix: str = "") -> str:
    """Evaluation directory name: the ablation, then one part for each way this evaluation
    is not the run's protocol evaluation at its scale, in this order:
    ``_<engine>``, ``_friction<mu>``, ``_restitution<e>`` (physics other than the policy's:
    ``trained`` maps physics_setup.EVAL_MAY_CHANGE keys to the values it was trained with),
    ``_cmd<vx>_<vy>_<wz>``
    (one fixed command), ``_seed<s>`` (another command stream), ``_n<robots>``,
    ``_ep<seconds>s`` (another episode length) and ``ckpt_suffix`` (another policy file
    than the run's exported one, see ``checkpoint_suffix``). The protocol itself is
    ``none`` (or ``no_torque``)."""
    p = protocol_eval(cfg.scale)
    tag = str(cfg.ablation)
    now = physics_setup.of_config(cfg)
    for key, was in _trained(cfg, trained).items():
        if physics_setup.mismatch({key: was}, {key: now[key]}) is not None:
            tag += physics_part(key, now[key])
    if cfg.eval.command is not None:
        tag += "_cmd" + "_".join(f"{float(v):g}" for v in cfg.eval.command)
    if int(cfg.eval.seed) != int(p["seed"]):
        tag += f"_seed{int(cfg.eval.seed)}"
    if int(cfg.eval.num_envs) != int(p["num_envs"]):
        tag += f"_n{int(cfg.eval.num_envs)}"
    if (cfg.eval.episode_s is None) != (p["episode_s"] is None) or (
            cfg.eval.episode_s is not None and float(cfg.eval.episode_s) != float(p["episode_s"])):
        tag += f"_ep{float(cfg.eval.episode_s if cfg.eval.episode_s is not None else cfg.task.episode_s):g}s"
    return tag + ckpt_suffix


def _file_part(path: Path) -> str:
    """A policy file's name in an eval folder: its stem, and its format where it is not .pt
    (``model_39``, ``policy_onnx``)."""
    return path.stem if path.suffix == ".pt" else f"{path.stem}_{path.suffix.lstrip('.')}"


def _path_hash(path: Path) -> str:
    return hashlib.sha1(str(Path(path).resolve()).encode()).hexdigest()[:8]


def checkpoint_suffix(cfg, ckpt: Path | None, trained: dict | None = None) -> str:
    """"" for the run's own exported policy.pt (or none), ``_<file>`` for another file of
    the run's directory (``_model_39``, ``_policy_onnx``), ``_ckpt-<file>-<8 hex of its
    absolute path>`` for a file of another run's directory (``_file_part``)."""
    if ckpt is None:
        return ""
    own = default_checkpoint(cfg, trained).resolve()
    c = Path(ckpt).resolve()
    if c == own:
        return ""
    if c.parent == own.parent:
        return f"_{_file_part(c)}"
    return f"_ckpt-{_file_part(c)}-{_path_hash(c)}"


def output_dir(cfg, ckpt: Path | None, saved, trained: dict | None) -> Path:
    """Where an evaluation writes. ``hydra.run.dir=<dir>`` on the command line decides it, as
    in every Hydra app. Otherwise: a policy file with no training config beside it (a
    download, a colleague's file) gets a folder of its own,
    runs/<scale>/checkpoints/<cell>/<file>-<8 hex of its path>/eval/<tag>; any other goes
    to the eval/<tag> of the run directory its config names (the training run's own)."""
    hc = HydraConfig.get()
    if any(o.split("=", 1)[0].lstrip("+") == "hydra.run.dir" for o in hc.overrides.hydra):
        return Path(hc.runtime.output_dir)
    run = default_checkpoint(cfg, trained).parent
    if ckpt is not None and saved is None:
        own = Path("runs") / cfg.scale / "checkpoints" / run.parent.name / f"{_file_part(Path(ckpt))}-{_path_hash(ckpt)}"
        return own / "eval" / eval_tag(cfg, trained)
    return run / "eval" / eval_tag(cfg, trained, checkpoint_suffix(cfg, ckpt, trained))


def overrides_from_checkpoint(argv: list[str]) -> list[str]:
    """With ``checkpoint=PATH``, take task, terrain, controller, the weights' granularity and
    the seed (those the command does not name) from the training config saved beside the
    checkpoint; ``main`` then checks everything else against it (and the network is the
    saved one)."""
    given = override_dict(argv)
    if "checkpoint" not in given or "experiment" in given:
        return argv
    ckpt = Path(given["checkpoint"])
    saved = rundir.saved_config(ckpt.parent)
    if saved is None:
        if "task" in given:
            return argv
        raise ConfigError(f"checkpoint={ckpt}: no config.yaml beside it to read the task from; "
                          f"add +task=velocity or +task=dash")
    extra = [] if "task" in given else [f"+task={saved.task.name}"]
    extra += [f"{g}={saved[g].name}" for g in ("terrain", "controller") if g not in given]
    granularity = OmegaConf.select(saved, "controller.granularity", default=None)
    if granularity is not None and "controller.granularity" not in given:  # the policy's action size
        extra.append(f"controller.granularity={granularity}")
    if "seed" not in given and saved.get("seed") is not None:  # the run's own seed<N> directory
        extra.append(f"seed={saved.seed}")
    return [*argv, *extra]


def match_checkpoint(cfg, saved, ckpt: Path, given: dict):
    """``cfg`` on the checkpoint's task, terrain, controller and physics: a command that names
    other ones is refused in one line naming both (the engine excepted:
    physics_setup.EVAL_MAY_CHANGE); what the command leaves out is taken from the record
    (the config is composed again with it)."""
    for key in ("task.name", "terrain.name", "controller.name", "controller.granularity"):
        was, now = OmegaConf.select(saved, key, default=None), OmegaConf.select(cfg, key, default=None)
        if was is not None and now != was:
            g = key.removesuffix(".name")
            raise ConfigError(f"{g}={now}: {ckpt} was trained with {g}={was}; "
                              f"leave {g} out to evaluate it on its own")
    rec, now = physics_setup.of_config(saved), physics_setup.of_config(cfg)
    extra = []
    for key in physics_setup.PHYSICS_KEYS:
        if physics_setup.mismatch({key: rec[key]}, {key: now[key]}) is None:
            continue
        named = key in given or (key == "actuator.armature" and "actuator" in given)
        if named and key in physics_setup.EVAL_MAY_CHANGE:
            continue
        if named:
            raise ConfigError(f"{key}={now[key]}: {ckpt} was trained with {key}={rec[key]}; "
                              f"leave {key} out to evaluate it on its own physics")
        extra.append(key)
    if not extra:
        return cfg
    from hydra import compose

    task_overrides = list(HydraConfig.get().overrides.task)
    cfg = compose(config_name="evaluate", overrides=[*task_overrides, *physics_setup.overrides(rec, extra)])
    validate(cfg, num_envs=cfg.eval.num_envs)
    return cfg


def fingerprint(cfg, ckpt: Path | None) -> str:
    """Hash of everything an evaluation's numbers depend on (config and policy file)."""
    parts = {k: OmegaConf.to_container(cfg[k], resolve=True)
             for k in ("task", "terrain", "controller", "actuator", "env")}
    # redo and trained_engine only choose whether and which file runs (its hash is below)
    parts["eval"] = {k: v for k, v in OmegaConf.to_container(cfg.eval, resolve=True).items()
                     if k not in ("redo", "trained_engine")}
    parts["ablation"] = cfg.ablation
    if ckpt is not None:
        parts["checkpoint"] = hashlib.sha1(ckpt.read_bytes()).hexdigest()
    return hashlib.sha1(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()[:16]


def default_checkpoint(cfg, trained: dict | None = None) -> Path:
    """The run's exported policy; the run is the one trained under ``trained``'s engine and
    ground (default: the config's), so an evaluation on other physics (sim to sim, another
    floor) finds, and writes beside, the run it checks."""
    t = _trained(cfg, trained)
    name = run_name(cfg.task.name, cfg.terrain.name, cfg.controller.name, t["env.sim.engine"], cfg.actuator.name,
                    t["terrain.friction"], t["terrain.restitution"], _arch(cfg, trained))
    return Path("runs") / cfg.scale / name / f"seed{cfg.seed}" / "policy.pt"


def check_engine_name(key: str, engine: str) -> None:
    from a1_softmix.sim.world import ENGINES

    if engine not in ENGINES:
        raise ConfigError(f"{key}={engine}: allowed values are {', '.join(ENGINES)}")


def default_run_checkpoint(cfg) -> Path:
    """The policy an evaluation without ``checkpoint=`` scores: the run trained on
    ``eval.trained_engine`` where given; else the run trained on the command's engine, or
    where there is none the run trained on the tables' engine (a sim-to-sim check: its eval
    folder and metrics.json name the engine it ran on)."""
    if cfg.eval.trained_engine is not None:
        check_engine_name("eval.trained_engine", cfg.eval.trained_engine)
        return default_checkpoint(cfg, {"env.sim.engine": cfg.eval.trained_engine})
    own = default_checkpoint(cfg)
    tables = default_checkpoint(cfg, TABLES_ENGINE)
    if own.is_file() or not tables.is_file():
        return own
    print(f"evaluating {tables} (trained on {physics_setup.LEGACY['env.sim.engine']}) on {cfg.env.sim.engine}")
    return tables


def run_protocol(cfg, policy, out_dir: Path) -> dict:
    """Roll out every robot for one episode; return the metrics and write the CSVs."""
    task = OmegaConf.to_object(cfg.task)
    if cfg.eval.command is not None:  # one fixed command for every robot
        task.commands = fixed_command(cfg.eval.command)
    if cfg.eval.episode_s is not None:
        task.episode_s = float(cfg.eval.episode_s)
    spec = batch_spec(cfg, cfg.eval.num_envs, cfg.eval.seed, cfg.ablation)
    spec.task = task
    spec.sanity = True
    n = spec.num_total
    weight_names = list(stack_layout(spec.controller).weight_names)
    dt = spec.sim.dt * spec.sim.decimation
    T = int(round(task.episode_s / dt))
    pool = RobotPool(spec, min(cfg.eval.num_workers, n), cfg.env.worker_timeout_s)
    b = pool.buffers
    rec = {k: [] for k in ("reward", "done", "terminated", "lin", "ang", "contact", "weights", "sanity")}
    bad_actions = np.zeros(n, dtype=np.int64)  # per robot: steps whose action was not finite
    t0 = time.time()
    try:
        pool.reset()
        cmd = b["command"].copy()
        for _ in progress_bar(iterable=range(T), desc="evaluate", unit="step"):
            if policy is not None:
                a = policy(b["obs"])
                count_nonfinite_actions(a, bad_actions)  # the stack runs them as zeros: count, not hide
                b["action"][:] = a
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
        "nonfinite_resets": nonfinite,  # robot resets forced by a non-finite physics state
        "nonfinite_actions": int(bad_actions.sum()),  # robot-steps whose policy action was NaN or infinite
        "robots_with_nonfinite_actions": int((bad_actions > 0).sum()),
        "wall_s": round(wall, 1),
    }
    motors = Actuator(spec.actuator)
    metrics["actuator"] = motors.summary()
    metrics.update(sanity.summarize(R["sanity"], valid, dt, float(motors.peak_power.sum()), motors.velocity_limit))
    for j, name in enumerate(stack_layout(spec.controller).metric_names):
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
    stack = stack_layout(cfg.controller)
    policy, ckpt, saved, trained = None, None, None, TABLES_ENGINE
    if stack.action_dim > 0:
        trained = None
        ckpt = Path(cfg.checkpoint) if cfg.checkpoint else default_run_checkpoint(cfg)
        saved = rundir.saved_config(ckpt.parent)
        if saved is not None:
            cfg = match_checkpoint(cfg, saved, ckpt, rundir.given_overrides())
            trained = {**physics_setup.of_config(saved), "arch": arch_of(saved)}
        # the network the policy was trained with, not the command's (the file decides its shape)
        actor = OmegaConf.select(saved, "train.actor", default=None) if saved is not None else None
        actor_cfg = heads.actor_config(OmegaConf.to_container(actor or cfg.train.actor, resolve=True), stack)
        policy = load_policy(ckpt, OBS_DIM, stack.action_dim, actor_cfg)
    out_dir = output_dir(cfg, ckpt, saved, trained)
    done = out_dir / "metrics.json"
    key = fingerprint(cfg, ckpt)
    if done.exists() and not cfg.eval.redo and json.loads(done.read_text()).get("fingerprint") == key:
        print(f"already evaluated: {done} (eval.redo=true to run again)")
        return json.loads(done.read_text())
    torch.set_num_threads(1)
    with rundir.lock(out_dir):
        metrics = run_protocol(cfg, policy, out_dir)
        metrics.update({
            "task": cfg.task.name, "terrain": cfg.terrain.name, "controller": cfg.controller.name,
            "ablation": cfg.ablation, "checkpoint": str(ckpt) if ckpt else None,
            "eval_seed": cfg.eval.seed, "command": list(cfg.eval.command) if cfg.eval.command else None,
            "engine": cfg.env.sim.engine, "physics": physics_setup.of_config(cfg),
            "physics_overrides": physics_of(cfg),  # how its physics differs from the tables' (config.TABLES_PHYSICS)
            "commit": cli.git_commit(), "fingerprint": key,
            # the command as given (one job's overrides under -m): runs.md names it beside the numbers
            "invocation": "python -m a1_softmix.evaluate " + shlex.join(HydraConfig.get().overrides.task),
        })
        metrics = cli.strict_json(metrics)
        rundir.record_from_hydra(out_dir, cfg)
        done.write_text(json.dumps(metrics, indent=2, allow_nan=False))
    print(json.dumps({k: metrics.get(k) for k in ("mean_return", "fall_rate", "vx_rmse", "mean_vx", "real_speed_m_s",
                                                  "sanity_violations")}))
    if metrics["nonfinite_actions"]:
        print(f"warning: the policy {ckpt} emitted non-finite actions on {metrics['nonfinite_actions']} robot-steps "
              f"({metrics['robots_with_nonfinite_actions']} of {metrics['num_episodes']} robots), run as zeros: "
              f"these metrics do not score that policy")
    if metrics["nonfinite_resets"]:
        print(f"warning: {metrics['nonfinite_resets']} robot resets for a non-finite physics state (metrics.json "
              f"nonfinite_resets)")
    print(f"wrote {done}")
    return metrics


if __name__ == "__main__":
    import sys

    try:
        sys.argv[1:] = overrides_from_checkpoint(sys.argv[1:])
        cli.entry(main, "evaluate")()
    except ConfigError as e:
        cli.die(str(e))
