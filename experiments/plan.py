"""What ``make reproduce`` trains and evaluates at each scale: the one list that the pipeline
(experiments/reproduce.py) and the report's progress table (experiments/report/progress.py) share.

The Table III/IV cells come from the sweep files themselves (conf/experiment/table3.yaml and
table4.yaml: the task in their defaults, the terrains and controllers in their sweeper
params), so adding a controller to a sweep adds it to the plan.
"""

from __future__ import annotations

from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "conf" / "experiment"
SCALES = ROOT / "conf" / "scale"

# Training seeds of every Table III/IV cell, and the MPC's evaluation seeds (it has no
# training seed; eval seed 12345 is the protocol's default). Smoke scale runs two of each,
# so every stage and the seed statistics run, in minutes.
SEEDS = {"paper": (1, 2, 3), "smoke": (1, 2)}
MPC_EVAL_SEEDS = {"paper": (12345, 12346, 12347), "smoke": (12345, 12346)}
# Baselines trained with seed 1 only (task, terrain, controller): the joint-PD
# comparison on flat velocity and the dash mix without the torque path.
BASELINES = (("velocity", "flat", "joint_pd"), ("dash", "flat", "position_only"))
TABLE_SWEEPS = ("table3", "table4")
# The A1's motors as physics (docs/engines.md): these cells trained again, seed 1, on MuJoCo
# under actuator=a1_dc_motor, and evaluated in both engines (results/motor_physics.md).
MOTOR_PHYSICS = ("env.sim.engine=mujoco", "actuator=a1_dc_motor")
MOTOR_PHYSICS_CELLS = (("dash", "flat", "proposed"), ("dash", "flat", "hybrid"), ("velocity", "flat", "proposed"))


def _default(cfg: dict, group: str) -> str | None:
    """The option a sweep file's defaults list picks for a group ('/task: x', 'override /controller: y')."""
    for d in cfg.get("defaults", []):
        if isinstance(d, dict):
            for k, v in d.items():
                if k.split()[-1] == f"/{group}":
                    return str(v)
    return None


def sweep_cells(experiment: str) -> list[tuple[str, str, str]]:
    """(task, terrain, controller) of every cell one conf/experiment/<experiment>.yaml sweeps
    (each of terrain and controller from its sweeper params, else from its defaults)."""
    path = EXPERIMENTS / f"{experiment}.yaml"
    cfg = yaml.safe_load(path.read_text())
    params = ((cfg.get("hydra") or {}).get("sweeper") or {}).get("params") or {}
    axes = {}
    for group in ("task", "terrain", "controller"):
        v = params.get(group, _default(cfg, group))
        if v is None:
            raise ValueError(f"{path}: names no {group} (in its defaults or hydra.sweeper.params)")
        axes[group] = [x.strip() for x in str(v).split(",")]  # Hydra's sweep syntax: a,b
    return [(k, t, c) for k in axes["task"] for t in axes["terrain"] for c in axes["controller"]]


def trainings(scale: str) -> list[tuple[str, str, str, int]]:
    """(task, terrain, controller, seed) of every training ``make reproduce`` runs at this scale."""
    cells = [c for e in TABLE_SWEEPS for c in sweep_cells(e)]
    return [(*c, s) for c in cells for s in SEEDS[scale]] + [(*b, 1) for b in BASELINES]


def mpc_evaluations(scale: str) -> list[tuple[str, str, str, int]]:
    """(task, terrain, 'mpc', eval seed) of every MPC evaluation (conf/experiment/mpc.yaml's cells)."""
    return [(*c, s) for c in sweep_cells("mpc") for s in MPC_EVAL_SEEDS[scale]]


def iterations(scale: str) -> int:
    """PPO iterations of every training at this scale (conf/scale/<scale>.yaml's train.max_iterations)."""
    return int(yaml.safe_load((SCALES / f"{scale}.yaml").read_text())["train"]["max_iterations"])
