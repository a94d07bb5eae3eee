"""The one list of what defines a run's physics, with the values of runs recorded before each
key existed.

A run is trained under one recipe, one network and one physics setup. All are recorded in every
checkpoint's ``infos["setup"]`` and in summary.json (``training_setup``); a run resumes or
counts as done only under the same (``mismatch`` against ``recorded``); an evaluation
replays a checkpoint on the physics it was trained on, read from the config saved beside
it (``of_config``), and refuses a command that names other physics, except the engine
(``EVAL_MAY_CHANGE``: the sim-to-sim check, written to its own eval folder).

A setup is a flat dict: ``{"train": recipe, "arch": the network (config.arch_of),
"actuator": name, "actuator.armature": kg m^2, "env.sim.dt": s, "env.sim.decimation": int, "env.sim.cone_friction": bool,
"env.sim.engine": "pybullet" | "mujoco", ..., "terrain.friction": float,
"terrain.restitution": float}`` (LEGACY lists every physics key).
"""

from __future__ import annotations

from omegaconf import OmegaConf

from a1_softmix.config import arch_of

# key -> the value of runs recorded before the key existed (commit 70948f3 and earlier for
# the recipe and step; no run had rotors before actuator.armature, or another engine than
# PyBullet before env.sim.engine). Order: the order of checks and of one-line errors.
LEGACY = {
    "actuator": "ideal",
    "actuator.armature": 0.0,
    "env.sim.dt": 0.005,
    "env.sim.decimation": 4,
    "env.sim.cone_friction": True,
    "env.sim.engine": "pybullet",
    # the motor-physics options and MuJoCo's contact settings (none existed before them)
    "actuator.braking": False,
    "actuator.curve_speed": "start",
    "actuator.joint_speed_clamp": None,
    "env.sim.mujoco.cone": "elliptic",
    "env.sim.mujoco.impratio": 1.0,
    "env.sim.mujoco.solref_timeconst": 0.005,
    # the ground: every run before these keys were recorded stood on the paper's (conf/terrain)
    "terrain.friction": 10.0,
    "terrain.restitution": 0.0,
}
PHYSICS_KEYS = tuple(LEGACY)
LEGACY_RECIPE = "legged_gym"
# Physics an evaluation may set other than the checkpoint's (the eval folder names it).
# The engine is the sim-to-sim check; the ground asks how a policy fares on another floor.
EVAL_MAY_CHANGE = ("env.sim.engine", "terrain.friction", "terrain.restitution")
# Keys every record is read as having when it does not name them: a record that names its
# actuator but not the step predates only the step's key, and is not checked for it.
ALWAYS_DEFAULTED = ("actuator.armature", "env.sim.engine", "actuator.braking", "actuator.curve_speed",
                    "actuator.joint_speed_clamp", "env.sim.mujoco.cone", "env.sim.mujoco.impratio",
                    "env.sim.mujoco.solref_timeconst", "terrain.friction", "terrain.restitution")
_TYPES = {"actuator": str, "actuator.armature": float, "env.sim.dt": float, "env.sim.decimation": int,
          "env.sim.cone_friction": bool, "env.sim.engine": str, "actuator.braking": bool,
          "actuator.curve_speed": str, "actuator.joint_speed_clamp": float, "env.sim.mujoco.cone": str,
          "env.sim.mujoco.impratio": float, "env.sim.mujoco.solref_timeconst": float,
          "terrain.friction": float, "terrain.restitution": float}


def _cast(key: str, value):
    return _TYPES[key](value) if value is not None else None


def of_config(cfg) -> dict:
    """The physics of a composed (or saved) config; a saved config from before a key existed
    gets that key's legacy value, and one without an actuator the legacy physics throughout."""
    out = {}
    has_actuator = OmegaConf.select(cfg, "actuator.name", default=None) is not None
    for key, legacy in LEGACY.items():
        path = "actuator.name" if key == "actuator" else key
        value = OmegaConf.select(cfg, path, default=None) if (has_actuator or not key.startswith("actuator")) else None
        out[key] = _cast(key, legacy if value is None else value)
    return out


def training_setup(cfg) -> dict:
    """What a run is trained under: the recipe, the physics and the network (``arch``:
    config.arch_of, '' for the paper's). The run's name holds the network too, but a run
    resumed in a directory of another name (``hydra.run.dir=``) must not load a checkpoint of
    another shape; records from before ``arch`` was recorded are not checked for it."""
    return {"train": str(cfg.train.recipe), **of_config(cfg), "arch": arch_of(cfg)}


def recorded(record: dict | None) -> dict:
    """The setup a checkpoint's infos or a summary.json records, with legacy values for what
    an older one does not name (see ALWAYS_DEFAULTED)."""
    r = dict(record or {})
    setup = dict(r.get("setup") or {})
    if "train" not in setup:
        setup["train"] = r.get("recipe") or LEGACY_RECIPE
    if "actuator" not in setup:
        act = r.get("actuator")
        setup["actuator"] = act.get("name") if isinstance(act, dict) else act
    if setup["actuator"] is None:  # nothing recorded: the physics of before the actuator models
        setup.update(LEGACY)
    for key in ALWAYS_DEFAULTED:
        setup.setdefault(key, LEGACY[key])
    return setup


def mismatch(was: dict, now: dict, skip: tuple = ()) -> tuple[str, object, object] | None:
    """(key, recorded value, value now) of the first key both name with different values."""
    for key, value in now.items():
        if key in skip or key not in was:
            continue
        same = _cast(key, was[key]) == _cast(key, value) if key in _TYPES else was[key] == value
        if not same:
            return key, was[key], value
    return None


def overrides(setup: dict, keys=PHYSICS_KEYS) -> list[str]:
    """Hydra overrides that set ``keys`` of ``setup`` (``actuator`` is the config group)."""
    return [f"{k}={str(setup[k]).lower() if isinstance(setup[k], bool) else setup[k]}" for k in keys if k in setup]
