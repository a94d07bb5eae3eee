"""Structured configs (Hydra checks types against them) and value checks.

Each config group under conf/ fills one field of ``Config``; ``validate`` checks the
values Hydra cannot (ranges, names) and raises ``ConfigError`` with one line that
names the key and what is allowed, before any worker starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from a1_softmix.control.stack import ABLATIONS, ControllerStack, StackConfig
from a1_softmix.envs.batch import BatchSpec, ResetNoise
from a1_softmix.errors import ConfigError
from a1_softmix.sim import terrain as terrain_mod
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import SimConfig
from a1_softmix.tasks.task import Task, TaskConfig

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
# The recipe and physics of runs from before either was recorded (commit 70948f3 and earlier):
# resume checks and checkpoint evaluation fill in what an old record does not name.
OLD_SETUP = {"train": "legged_gym", "actuator": "ideal", "env.sim.dt": 0.005, "env.sim.decimation": 4,
             "env.sim.cone_friction": True}


@dataclass
class EnvConfig:
    num_envs: int = 256
    num_workers: int = 2  # worker processes (default one per core); 0 = in-process
    sim: SimConfig = field(default_factory=SimConfig)
    reset_noise: ResetNoise = field(default_factory=ResetNoise)
    worker_timeout_s: float = 120.0


@dataclass
class TrainConfig:
    recipe: str = "legged_gym"  # the conf/train/<recipe>.yaml a run was trained with (checked on resume)
    max_iterations: int = 2000
    num_steps_per_env: int = 24
    save_interval: int = 50
    torch_threads: int = 2
    weights_every_steps: int = 100  # weight means to weights.csv every this many env steps
    export: str = "jit"  # jit | onnx | none
    algorithm: dict = field(default_factory=dict)  # rsl-rl PPO arguments
    actor: dict = field(default_factory=dict)
    critic: dict = field(default_factory=dict)


@dataclass
class EvalConfig:
    num_envs: int = 64
    num_workers: int = 2
    seed: int = 12345  # command stream, separate from training's
    command: Optional[list] = None  # [vx, vy, wz] for every robot
    traces: bool = True  # per-robot, per-step CSV of weights, contacts, velocity
    episode_s: Optional[float] = None  # null: the task's episode length (20 s); smoke scale shortens it
    redo: bool = False  # evaluate again even if metrics.json is newer than the checkpoint


@dataclass
class Config:
    task: TaskConfig = MISSING
    terrain: TerrainConfig = field(default_factory=TerrainConfig)
    controller: StackConfig = field(default_factory=StackConfig)
    actuator: ActuatorConfig = field(default_factory=ActuatorConfig)
    env: EnvConfig = field(default_factory=EnvConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    eval: EvalConfig = field(default_factory=EvalConfig)
    scale: str = "paper"
    seed: int = 1
    resume: Any = "auto"  # auto | true (must resume) | false (start over) | a checkpoint path
    checkpoint: Optional[str] = None  # evaluate: the model_<it>.pt or exported policy
    ablation: str = "none"
    run_name: str = "${task.name}_${terrain.name}_${controller.name}"


def register_configs() -> None:
    ConfigStore.instance().store(name="base_config", node=Config)


def group_options(group: str) -> list[str]:
    """Names of the YAML files in conf/<group>/."""
    return sorted(p.stem for p in (CONF_DIR / group).glob("*.yaml"))


def controller_trainable(name: str) -> bool:
    """conf/controller/<name>.yaml's ``trainable`` (false: evaluated only, like the MPC)."""
    path = CONF_DIR / "controller" / f"{name}.yaml"
    return bool(OmegaConf.load(path).get("trainable", True)) if path.is_file() else True


def check_task_given(cfg) -> None:
    if OmegaConf.is_missing(cfg, "task"):
        opts = " or ".join(f"+task={t}" for t in group_options("task"))
        raise ConfigError(f"task: no task given; add {opts}")


def _positive(key: str, value, minimum=1) -> None:
    if value is None or value < minimum:
        raise ConfigError(f"{key}={value}: must be >= {minimum}")


def validate(cfg, num_envs: int | None = None) -> None:
    """Check every value Hydra's types do not; raise ConfigError naming the key."""
    check_task_given(cfg)
    n = cfg.env.num_envs if num_envs is None else num_envs
    _positive("env.num_envs" if num_envs is None else "eval.num_envs", n)
    _positive("env.num_workers", cfg.env.num_workers, 0)
    if num_envs is None and cfg.env.num_workers > n:
        raise ConfigError(f"env.num_workers={cfg.env.num_workers}: must be <= env.num_envs ({n})")
    _positive("eval.num_workers", cfg.eval.num_workers, 0)  # evaluations use min(it, eval.num_envs)
    sim = cfg.env.sim
    if not sim.dt > 0:
        raise ConfigError(f"env.sim.dt={sim.dt}: must be > 0 [s]")
    _positive("env.sim.decimation", sim.decimation)
    _positive("env.sim.robots_per_world", sim.robots_per_world)
    _positive("env.sim.solver_iterations", sim.solver_iterations)
    _positive("train.max_iterations", cfg.train.max_iterations)
    _positive("train.num_steps_per_env", cfg.train.num_steps_per_env)
    _positive("train.save_interval", cfg.train.save_interval)
    _positive("train.torch_threads", cfg.train.torch_threads)
    _positive("train.weights_every_steps", cfg.train.weights_every_steps)
    if not cfg.env.worker_timeout_s > 0:
        raise ConfigError(f"env.worker_timeout_s={cfg.env.worker_timeout_s}: must be > 0 [s]")
    for key, seed in (("seed", cfg.seed), ("eval.seed", cfg.eval.seed)):
        if not 0 <= seed < 2**32:  # numpy's seed range
            raise ConfigError(f"{key}={seed}: must be in [0, 2**32)")
    if cfg.train.export not in ("jit", "onnx", "none"):
        raise ConfigError(f"train.export={cfg.train.export!r}: allowed: jit, onnx, none")
    if cfg.ablation not in ABLATIONS:
        raise ConfigError(f"ablation={cfg.ablation!r} is not allowed; allowed: {', '.join(ABLATIONS)}")
    terrain_mod.check(cfg.terrain)
    if cfg.eval.episode_s is not None and not cfg.eval.episode_s > 0:
        raise ConfigError(f"eval.episode_s={cfg.eval.episode_s}: must be > 0 [s] or null")
    if cfg.eval.command is not None and (len(cfg.eval.command) != 3
                                         or not all(math.isfinite(float(v)) for v in cfg.eval.command)):
        raise ConfigError(f"eval.command={list(cfg.eval.command)}: give [vx, vy, wz], finite [m/s, m/s, rad/s]")
    Task(cfg.task)  # reward terms and command ranges
    Actuator(cfg.actuator)  # positive, finite limits
    ControllerStack(cfg.controller, 1, sim.dt, cfg.ablation)  # names, kinds, gains


def batch_spec(cfg, num_envs: int, seed: int, ablation: str = "none") -> BatchSpec:
    """The picklable spec the pool's workers build their robots from."""
    to_obj = OmegaConf.to_object
    return BatchSpec(
        num_total=num_envs,
        seed=seed,
        sim=to_obj(cfg.env.sim),
        terrain=to_obj(cfg.terrain),
        task=to_obj(cfg.task),
        controller=to_obj(cfg.controller),
        actuator=to_obj(cfg.actuator),
        reset_noise=to_obj(cfg.env.reset_noise),
        ablation=ablation,
    )
