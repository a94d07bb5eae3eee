"""Structured configs (Hydra checks types against them) and value checks.

Each config group under conf/ fills one field of ``Config``; ``validate`` checks the
values Hydra cannot (ranges, names) and raises ``ConfigError`` with one line that
names the key and what is allowed, before any worker starts.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Optional

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, OmegaConf

from a1_softmix.control.stack import ABLATIONS, ControllerStack, StackConfig
from a1_softmix.envs.batch import BatchSpec, ResetNoise
from a1_softmix.errors import ConfigError
from a1_softmix.overrides import override_key
from a1_softmix.sim import terrain as terrain_mod
from a1_softmix.sim.actuator import Actuator, ActuatorConfig
from a1_softmix.sim.terrain import TerrainConfig
from a1_softmix.sim.world import SimConfig, check_engine
from a1_softmix.tasks.task import COMMAND_KEYS, Task, TaskConfig

CONF_DIR = Path(__file__).resolve().parent.parent / "conf"
# A robot costs about 5.4 MB of PSS at 256 robots (results/bench.json peak_pss_mb_256), its
# world, buffers and share of the rollout storage included: 6 MB leaves headroom.
BYTES_PER_ROBOT = 6 * 2**20
MAX_ITERATIONS = 10**7  # 2000 is the paper's; beyond this a typo, not a plan
MAX_DT = 0.02  # physics step [s]: 4x legged_gym's 5 ms; past it contacts explode
MAX_DECIMATION = 100
EXPORTS = ("jit", "onnx")  # train.export's formats


def max_robots() -> int:
    """The most robots this machine's memory holds (psutil's total / BYTES_PER_ROBOT)."""
    import psutil

    return max(1, int(psutil.virtual_memory().total // BYTES_PER_ROBOT))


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
    # exported at the end: jit -> policy.pt (TorchScript), onnx -> policy.onnx (checked against
    # the actor by onnxruntime: a1_softmix.onnx_policy); [] exports nothing
    export: list = field(default_factory=lambda: ["jit", "onnx"])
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
    # without checkpoint=: the engine the run to evaluate was trained on (null: the command's
    # engine if it has that run, else the tables'); a sim-to-sim stage names it
    trained_engine: Optional[str] = None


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
    run_name: str = ("${a1.run_name:${task.name},${terrain.name},${controller.name},${env.sim.engine},${actuator.name},"
                     "${terrain.friction},${terrain.restitution},"
                     "${a1.arch:${controller.granularity},${train.recipe},${train.actor}}}")


# The physics of the paper tables: a run on other physics says so in its name and its command.
# Each key's part of a run's name where it differs (RUN_NAME_PARTS: "{}" is the value itself).
# The ground is the paper's (conf/terrain: friction 10.0 on the toe's 0.5, restitution 0.0).
TABLES_PHYSICS = {"env.sim.engine": "pybullet", "actuator": "a1_motor", "terrain.friction": 10.0,
                  "terrain.restitution": 0.0}
RUN_NAME_PARTS = {"env.sim.engine": "{}", "actuator": "{}", "terrain.friction": "friction{:g}",
                  "terrain.restitution": "restitution{:g}"}


def other_physics(engine: str = "pybullet", actuator: str = "a1_motor", friction: float = 10.0,
                  restitution: float = 0.0) -> dict[str, Any]:
    """The overrides (key: value) by which a run's physics differs from TABLES_PHYSICS."""
    given = dict(zip(TABLES_PHYSICS, (engine, actuator, float(friction), float(restitution))))
    return {k: v for k, v in given.items() if v != TABLES_PHYSICS[k]}


def physics_of(cfg) -> dict[str, Any]:
    """other_physics of a composed config (the run's name and command parts)."""
    return other_physics(cfg.env.sim.engine, cfg.actuator.name, cfg.terrain.friction, cfg.terrain.restitution)


def physics_part(key: str, value) -> str:
    """'_<part>' that names ``key``'s value in a run's name or an eval folder's tag."""
    return "_" + RUN_NAME_PARTS[key].format(value)


def override_args(overrides: dict[str, Any]) -> str:
    """' key=value' for each override, as a command line spells them (after a space)."""
    return "".join(f" {k}={v:g}" if isinstance(v, float) else f" {k}={v}" for k, v in overrides.items())


def run_name(task: str, terrain: str, controller: str, engine: str = "pybullet", actuator: str = "a1_motor",
             friction: float = 10.0, restitution: float = 0.0, arch: str = "") -> str:
    """A training run's directory name: <task>_<terrain>_<controller>, then a part for each
    way its physics differs from the tables' (PyBullet, a1_motor, the paper's ground), in
    TABLES_PHYSICS order, then ``arch`` (``arch_part``: a network other than the paper's):
    ``dash_flat_proposed_mujoco_a1_dc_motor_friction1.6``, ``..._mujoco_a1_dc_motor_leg``."""
    extra = "".join(physics_part(k, v) for k, v in other_physics(engine, actuator, friction, restitution).items())
    return f"{task}_{terrain}_{controller}{extra}{arch}"


def _dims(d) -> str:
    return "x".join(str(int(x)) for x in d) or "0"


def arch_part(granularity: str = "robot", recipe: str | None = None, actor=None) -> str:
    """The run-name part of a network other than the paper's: ``_<granularity>`` for weights
    per leg or joint, ``_mlp<h1>x<h2>...`` for other hidden sizes than the recipe's actor
    (conf/train/<recipe>.yaml), ``_heads<trunk>-p<position head>-t<torque head>`` for a head
    per controller group (a1_softmix.heads); '' for the paper's."""
    out = "" if granularity in (None, "robot") else f"_{granularity}"
    if actor is None or recipe is None:
        return out
    a = actor if isinstance(actor, dict) else OmegaConf.to_container(actor, resolve=True)
    path = CONF_DIR / "train" / f"{recipe}.yaml"
    base = OmegaConf.to_container(OmegaConf.load(path).actor, resolve=True) if path.is_file() else {}
    if a.get("trunk_dims") is not None:
        heads = a.get("head_dims") or {}
        return out + "_heads" + _dims(a["trunk_dims"]) + "".join(f"-{k[0]}{_dims(v)}" for k, v in sorted(heads.items()))
    if a.get("hidden_dims") is not None and list(a["hidden_dims"]) != list(base.get("hidden_dims") or []):
        return out + "_mlp" + _dims(a["hidden_dims"])
    return out


def arch_of(cfg) -> str:
    """arch_part of a composed or saved config."""
    return arch_part(OmegaConf.select(cfg, "controller.granularity", default="robot"),
                     OmegaConf.select(cfg, "train.recipe", default=None), OmegaConf.select(cfg, "train.actor", default=None))


# Overrides that choose the network (arch_part's inputs): a run's command names them.
ARCH_KEYS = ("controller.granularity", "train.actor", "actor")


def arch_overrides(overrides) -> list[str]:
    """The command-line overrides (Hydra's, as typed) among ``overrides`` that choose the
    network: ``controller.granularity=leg``, ``train.actor.hidden_dims=[128,64,32]``,
    ``+actor=group_heads``."""
    def chooses_network(key: str) -> bool:
        return any(key == k or key.startswith(k + ".") for k in ARCH_KEYS)

    return [o for o in overrides if chooses_network(override_key(o))]


if not OmegaConf.has_resolver("a1.run_name"):
    OmegaConf.register_new_resolver("a1.run_name", run_name)
if not OmegaConf.has_resolver("a1.arch"):
    OmegaConf.register_new_resolver("a1.arch", arch_part)


def compose_config(overrides=(), config_name: str = "config"):
    """The config ``python -m a1_softmix.<entry> <overrides>`` composes (conf/<config_name>.yaml),
    outside a Hydra app: for the benchmark, the scripts and the tests."""
    from hydra import compose, initialize_config_dir

    register_configs()
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        return compose(config_name=config_name, overrides=list(overrides))


def register_configs() -> None:
    from a1_softmix.control.base import registered

    cs = ConfigStore.instance()
    cs.store(name="base_config", node=Config)
    # Each controller's Params defaults, for a conf/controller/ file to take a member's
    # from (mpc.yaml: ``- /controller_params/mpc@members.mpc``). A plain dict, not the
    # dataclass: members stay dicts in the spec, as the stack expects.
    for name, cls in registered().items():
        cs.store(group="controller_params", name=name, node=asdict(cls.Params()))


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


def _positive(key: str, value, minimum=1, maximum=None, why: str = "") -> None:
    if value is None or value < minimum:
        raise ConfigError(f"{key}={value}: must be >= {minimum}")
    if maximum is not None and value > maximum:
        raise ConfigError(f"{key}={value}: must be <= {maximum}{why}")


def _in_range(key: str, value, low: float, high: float, low_open: bool = False, unit: str = "") -> None:
    """value finite and in [low, high] ((low, high] with low_open)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{key}={value}: give a number") from None
    ok = math.isfinite(v) and (v > low if low_open else v >= low) and v <= high
    if not ok:
        raise ConfigError(f"{key}={value}: must be in {'(' if low_open else '['}{low:g}, {high:g}]{unit}")


def _check_dims(key: str, dims, allow_empty: bool = False) -> None:
    if (not dims and not (allow_empty and dims is not None)) or not all(
            isinstance(d, int) and 1 <= d <= 65536 for d in dims):
        raise ConfigError(f"{key}={list(dims) if dims is not None else dims}: "
                          f"give {'zero' if allow_empty else 'one'} or more layer sizes, integers in [1, 65536]")


def _check_network(key: str, net) -> None:
    """hidden_dims of an MLP; or, for a trunk with a head per controller group (a1_softmix.heads,
    ``trunk_dims`` and ``head_dims``), each of those (a head may have no hidden layer)."""
    if net is not None and net.get("trunk_dims") is not None:
        _check_dims(f"{key}.trunk_dims", net.get("trunk_dims"))
        heads = net.get("head_dims") or {}
        if not heads:
            raise ConfigError(f"{key}.head_dims: give the hidden sizes of each group's head (position, torque)")
        for group, dims in heads.items():
            _check_dims(f"{key}.head_dims.{group}", dims, allow_empty=True)
        return
    _check_dims(f"{key}.hidden_dims", net.get("hidden_dims") if net is not None else None)


def check_train(t, num_envs: int) -> None:
    """train.*: iteration counts, PPO coefficients and network sizes (rsl-rl checks none of
    them before the first rollout)."""
    _positive("train.max_iterations", t.max_iterations, 1, MAX_ITERATIONS)
    _positive("train.num_steps_per_env", t.num_steps_per_env, 1, 10**5)
    _positive("train.save_interval", t.save_interval)
    _positive("train.torch_threads", t.torch_threads, 1, 1024)
    _positive("train.weights_every_steps", t.weights_every_steps)
    a = t.algorithm
    samples = num_envs * t.num_steps_per_env
    if "num_mini_batches" in a:
        _positive("train.algorithm.num_mini_batches", a.num_mini_batches, 1, samples,
                  f" (env.num_envs x train.num_steps_per_env = {samples} samples)")
    if "num_learning_epochs" in a:
        _positive("train.algorithm.num_learning_epochs", a.num_learning_epochs, 1, 1000)
    for key, low, high, low_open in (("learning_rate", 0.0, 1.0, True), ("gamma", 0.0, 1.0, True),
                                     ("lam", 0.0, 1.0, False), ("clip_param", 0.0, 10.0, True),
                                     ("value_loss_coef", 0.0, 1e3, False), ("entropy_coef", 0.0, 1e3, False),
                                     ("max_grad_norm", 0.0, 1e6, True), ("desired_kl", 0.0, 10.0, True),
                                     ("bounds_loss_coef", 0.0, 1e6, False)):
        if a.get(key) is not None:
            _in_range(f"train.algorithm.{key}", a[key], low, high, low_open)
    if a.get("schedule") is not None and a.schedule not in ("adaptive", "fixed"):
        raise ConfigError(f"train.algorithm.schedule={a.schedule!r}: allowed: adaptive, fixed")
    _check_network("train.actor", t.actor)
    _check_network("train.critic", t.critic)
    std = OmegaConf.select(t, "actor.distribution_cfg.init_std", default=None)
    if std is not None:
        _in_range("train.actor.distribution_cfg.init_std", std, 0.0, 100.0, True)


def validate(cfg, num_envs: int | None = None) -> None:
    """Check every value Hydra's types do not; raise ConfigError naming the key."""
    check_task_given(cfg)
    n = cfg.env.num_envs if num_envs is None else num_envs
    cap = max_robots()
    _positive("env.num_envs" if num_envs is None else "eval.num_envs", n, 1, cap,
              f" (this machine's memory at {BYTES_PER_ROBOT // 2**20} MB a robot)")
    _positive("env.num_workers", cfg.env.num_workers, 0)
    if num_envs is None and cfg.env.num_workers > n:
        raise ConfigError(f"env.num_workers={cfg.env.num_workers}: must be <= env.num_envs ({n})")
    _positive("eval.num_workers", cfg.eval.num_workers, 0)  # evaluations use min(it, eval.num_envs)
    sim = cfg.env.sim
    if not sim.dt > 0:
        raise ConfigError(f"env.sim.dt={sim.dt}: must be > 0 [s]")
    _in_range("env.sim.dt", sim.dt, 0.0, MAX_DT, True, " [s]")
    _positive("env.sim.decimation", sim.decimation, 1, MAX_DECIMATION)
    _positive("env.sim.robots_per_world", sim.robots_per_world, 1, 4096)
    _positive("env.sim.solver_iterations", sim.solver_iterations, 1, 10**4)
    _in_range("env.sim.spacing", sim.spacing, 0.0, 100.0, True, " [m]")
    check_engine(sim)  # env.sim.engine and env.sim.mujoco
    check_train(cfg.train, cfg.env.num_envs)
    if not cfg.env.worker_timeout_s > 0:
        raise ConfigError(f"env.worker_timeout_s={cfg.env.worker_timeout_s}: must be > 0 [s]")
    _in_range("env.worker_timeout_s", cfg.env.worker_timeout_s, 0.0, 86400.0, True, " [s]")
    for key, seed in (("seed", cfg.seed), ("eval.seed", cfg.eval.seed)):
        if not 0 <= seed < 2**32:  # numpy's seed range
            raise ConfigError(f"{key}={seed}: must be in [0, 2**32)")
    bad = [e for e in cfg.train.export if e not in EXPORTS]
    if bad:
        raise ConfigError(f"train.export={list(cfg.train.export)}: {bad[0]!r} is no format; allowed: a list of "
                          f"{', '.join(EXPORTS)} (train.export=[] for none)")
    if cfg.ablation not in ABLATIONS:
        raise ConfigError(f"ablation={cfg.ablation!r} is not allowed; allowed: {', '.join(ABLATIONS)}")
    terrain_mod.check(cfg.terrain)
    if cfg.eval.episode_s is not None and not cfg.eval.episode_s > 0:
        raise ConfigError(f"eval.episode_s={cfg.eval.episode_s}: must be > 0 [s] or null")
    if cfg.eval.episode_s is not None:
        _in_range("eval.episode_s", cfg.eval.episode_s, 0.0, 3600.0, True, " [s]")
    _positive("eval.num_envs", cfg.eval.num_envs, 1, cap, f" (this machine's memory at {BYTES_PER_ROBOT // 2**20} MB a robot)")
    if cfg.eval.command is not None and (len(cfg.eval.command) != 3
                                         or not all(math.isfinite(float(v)) for v in cfg.eval.command)):
        raise ConfigError(f"eval.command={list(cfg.eval.command)}: give [vx, vy, wz], finite [m/s, m/s, rad/s]")
    Task(cfg.task)  # reward terms and command ranges
    Actuator(cfg.actuator)  # positive, finite limits
    ControllerStack(cfg.controller, 1, sim.dt, cfg.ablation)  # names, kinds, gains


def fixed_command(command) -> dict[str, list[float]]:
    """task.commands that give every robot the one command [vx, vy, wz] (tasks.task.COMMAND_KEYS)."""
    return {k: [float(v), float(v)] for k, v in zip(COMMAND_KEYS, command, strict=True)}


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
