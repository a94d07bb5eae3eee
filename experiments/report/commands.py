"""The command that made each number: a training's from its summary.json, an evaluation's from
its metrics.json (the one it recorded, else rebuilt from what the file and its run's folder
say: cell, seed, ablation, physics, engines, eval seed, robots and episode)."""

from __future__ import annotations

import math
import re

from a1_softmix.config import EvalConfig, controller_trainable, other_physics, override_args

DEFAULT_EVAL_SEED = EvalConfig.seed


def training_command(summary: dict) -> str:
    """A run's training command from its summary.json, with its physics overrides where the
    summary predates their being written into it (config.other_physics of its setup)."""
    setup = summary.get("setup") or {}
    physics = other_physics(setup.get("env.sim.engine", "pybullet"), setup.get("actuator", "a1_motor"),
                            setup.get("terrain.friction", 10.0), setup.get("terrain.restitution", 0.0))
    cmd = summary["command"]
    return cmd + override_args({k: v for k, v in physics.items() if f" {k}=" not in cmd})


def _given(value) -> bool:
    return value is not None and not (isinstance(value, float) and math.isnan(value))


def eval_command(r: dict) -> str:
    """``python -m a1_softmix.evaluate ...`` that reproduces one row of runs.load_metrics: its
    recorded ``invocation`` where the metrics.json has one, else rebuilt. The physics is the
    evaluation's own (``physics_overrides``, else ``physics``); ``eval.trained_engine`` names the
    run's engine where it differs from the evaluation's (a run with no ``trained_engine`` is the
    tables', trained in PyBullet)."""
    if _given(r.get("invocation")):
        return str(r["invocation"])
    parts = [f"+task={r['task']}", f"terrain={r['terrain']}", f"controller={r['controller']}"]
    if controller_trainable(r["controller"]):
        parts.append(f"seed={r['seed']}")
    if _given(r.get("ablation")) and r["ablation"] != "none":
        parts.append(f"ablation={r['ablation']}")
    phys = r.get("physics_overrides")
    engine = r.get("engine") if _given(r.get("engine")) else "pybullet"
    if not isinstance(phys, dict):
        p = r.get("physics") if isinstance(r.get("physics"), dict) else {}
        phys = other_physics(engine, p.get("actuator", "a1_motor"), p.get("terrain.friction", 10.0),
                             p.get("terrain.restitution", 0.0))
    cmd = "python -m a1_softmix.evaluate " + " ".join(parts) + override_args(phys)
    trained = r.get("trained_engine") if _given(r.get("trained_engine")) else "pybullet"
    if trained != engine and controller_trainable(r["controller"]):
        cmd += ("" if "env.sim.engine" in phys else f" env.sim.engine={engine}") + f" eval.trained_engine={trained}"
    tag = str(r.get("tag", ""))
    if _given(r.get("eval_seed")) and int(r["eval_seed"]) != DEFAULT_EVAL_SEED:
        cmd += f" eval.seed={int(r['eval_seed'])}"
    if m := re.search(r"_n(\d+)", tag):
        cmd += f" eval.num_envs={m.group(1)}"
    if m := re.search(r"_ep([0-9.]+)s", tag):
        cmd += f" eval.episode_s={m.group(1)}"
    return cmd
