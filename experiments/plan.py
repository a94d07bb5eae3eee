"""What ``make reproduce`` trains and evaluates at each scale: the one list that the pipeline
(experiments/reproduce.py) and the report's progress table (experiments/report/progress.py) share.

The Table III/IV cells come from the sweep files themselves (conf/experiment/table3.yaml and
table4.yaml: the task in their defaults, the terrains and controllers in their sweeper
params), so adding a controller to a sweep adds it to the plan.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from a1_softmix.config import run_name

ROOT = Path(__file__).resolve().parent.parent
EXPERIMENTS = ROOT / "conf" / "experiment"
SCALES = ROOT / "conf" / "scale"

# Training seeds of every Table III/IV cell, and the MPC's evaluation seeds (it has no
# training seed; eval seed 12345 is the protocol's default). Smoke scale runs two of each,
# so every stage and the seed statistics run, in minutes.
SEEDS = {"paper": (1, 2, 3), "smoke": (1, 2)}
MPC_EVAL_SEEDS = {"paper": (12345, 12346, 12347), "smoke": (12345, 12346)}
# Baselines (task, terrain, controller): the joint-PD comparison on flat velocity and
# the dash mix without the torque path; seed 1 only under the tables' physics.
BASELINES = (("velocity", "flat", "joint_pd"), ("dash", "flat", "position_only"))
TABLE_SWEEPS = ("table3", "table4")
ENGINES = ("pybullet", "mujoco")


@dataclass(frozen=True)
class Setting:
    """One physics setting the answer is checked under: one entry of SETTINGS.

    overrides: the Hydra overrides of its physics (everything else is the paper's); its
        runs are named by that physics (config.run_name), so the overrides decide its folders.
    seeds, baseline_seeds: training seeds per scale of the Table III/IV cells and of BASELINES.
    cells: the (task, terrain, controller) it trains; None for every table cell and baseline.
    engines: where every policy is evaluated on the protocol, its training engine first.
    mpc: whether the MPC is evaluated under it (each engine, MPC_EVAL_SEEDS).
    table: whether its numbers make verdict columns (else a row of "Beyond the paper"), one per
        engine of ``verdict_in`` (None: every engine it is evaluated in).
    answer: the setting whose verdicts, where its engines agree, are the robust answer.
    """

    name: str
    overrides: tuple[str, ...]
    seeds: dict
    baseline_seeds: dict
    cells: tuple | None = None
    engines: tuple[str, ...] = ("pybullet", "mujoco")
    mpc: bool = True
    table: bool = True
    verdict_in: tuple[str, ...] | None = None
    answer: bool = False
    about: str = ""

    @property
    def verdict_engines(self) -> tuple[str, ...]:
        return self.verdict_in or self.engines

    @property
    def physics(self) -> dict[str, str]:
        """The overrides as key -> value (the config group ``actuator`` by its name)."""
        return dict(o.split("=", 1) for o in self.overrides)

    @property
    def engine(self) -> str:
        """The engine its policies are trained on."""
        return self.physics.get("env.sim.engine", "pybullet")

    def run_name(self, task: str, terrain: str, controller: str) -> str:
        """The run directory name of a cell trained under this setting (config.run_name)."""
        p = self.physics
        return run_name(task, terrain, controller, self.engine, p.get("actuator", "a1_motor"),
                        float(p.get("terrain.friction", 10.0)), float(p.get("terrain.restitution", 0.0)))

    def mpc_run_name(self, task: str, terrain: str) -> str:
        """The MPC's run directory under this setting: it has no training, so its folder is under
        the tables' engine and its evaluations name the engine they ran on (evaluate.eval_tag)."""
        p = self.physics
        return run_name(task, terrain, "mpc", "pybullet", p.get("actuator", "a1_motor"),
                        float(p.get("terrain.friction", 10.0)), float(p.get("terrain.restitution", 0.0)))


# The one list of physics settings: the plan, the pipeline (experiments/reproduce.py), the
# report and its progress table read them from here; a third setting is one more entry.
MOTOR_PHYSICS = ("env.sim.engine=mujoco", "actuator=a1_dc_motor")
SETTINGS = {s.name: s for s in (
    # its sim-to-sim evaluations in MuJoCo are results/README.md's own table, not a verdict column
    Setting("tables", (), SEEDS, {"paper": (1,), "smoke": (1,)}, verdict_in=("pybullet",),
            about="PyBullet, actuator=a1_motor: the design's engine and the first tables"),
    # the A1's motors as physics (docs/engines.md), trained on MuJoCo where a cell is 3x cheaper
    Setting("motor_physics", MOTOR_PHYSICS, {"paper": (1, 2, 3, 4, 5), "smoke": (1, 2)},
            {"paper": (1, 2, 3), "smoke": (1,)}, engines=("mujoco", "pybullet"), answer=True,
            about="MuJoCo, actuator=a1_dc_motor (rotor inertia, braking, the curve held within each step)"),
    # Beyond the paper: the dash on MuJoCo Menagerie's A1 foot friction (0.8 at the toe: the
    # ground's 1.6 x the URDF toe's 0.5) instead of the paper's 10 (5 at the toe)
    Setting("motor_physics_mu0.8", (*MOTOR_PHYSICS, "terrain.friction=1.6"), {"paper": (1, 2, 3), "smoke": (1,)},
            {}, cells=(("dash", "flat", "proposed"), ("dash", "flat", "hybrid")), engines=("mujoco", "pybullet"),
            mpc=False, table=False,
            about="motor physics on a ground of mu 0.8 at the toe (MuJoCo Menagerie's A1), not the paper's 5"),
)}
def answer_setting() -> str:
    """The name of the setting whose verdicts are the robust answer (Setting.answer)."""
    return next(n for n, st in SETTINGS.items() if st.answer)


# The motor_physics cells whose seed 1 results/motor_physics.md sets beside the tables' cell.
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


def setting_cells(setting: Setting) -> tuple[list[tuple[str, str, str]], list[tuple[str, str, str]]]:
    """(table cells, baseline cells) that ``setting`` trains."""
    table = [c for e in TABLE_SWEEPS for c in sweep_cells(e)]
    if setting.cells is None:
        return table, list(BASELINES)
    return [c for c in setting.cells if c in table], [c for c in setting.cells if c not in table]


def trainings(scale: str, setting: str = "tables") -> list[tuple[str, str, str, int]]:
    """(task, terrain, controller, seed) of every training ``make reproduce`` runs at this scale
    under one setting of SETTINGS."""
    st = SETTINGS[setting]
    cells, baselines = setting_cells(st)
    return ([(*c, s) for c in cells for s in st.seeds[scale]]
            + [(*b, s) for b in baselines for s in st.baseline_seeds.get(scale, ())])


def mpc_evaluations(scale: str, setting: str = "tables") -> list[tuple[str, str, str, int]]:
    """(task, terrain, 'mpc', eval seed) of every MPC evaluation (conf/experiment/mpc.yaml's
    cells) under one setting; none where the setting leaves the MPC out."""
    if not SETTINGS[setting].mpc:
        return []
    return [(*c, s) for c in sweep_cells("mpc") for s in MPC_EVAL_SEEDS[scale]]


def iterations(scale: str) -> int:
    """PPO iterations of every training at this scale (conf/scale/<scale>.yaml's train.max_iterations)."""
    return int(yaml.safe_load((SCALES / f"{scale}.yaml").read_text())["train"]["max_iterations"])


# ----------------------------------------------------------------------------- open questions
# The paper's own open questions and the weight granularity (issue 41), each arm trained under
# OPEN_SETTING beside that setting's own cells (the paper's network: the reference), seeds 1-3.
OPEN_SETTING = "motor_physics"
QUESTIONS = {
    "granularity": ("Its weights are one pair per robot, though nothing in the method says so (issue 41): are "
                    "weights per leg or per joint better?"),
    "fourth_controller": ("\"adding more potentially helpful low level controller will enlarge the action space, "
                          "which will cause the network harder to train\" (Discussions)"),
    "size": "\"The balance between more controllers and network size should be investigated\" (Discussions)",
    "depth": ("\"different controllers represent different levels of complexity ... and should require different "
              "depth of network\" (Discussions)"),
}
OPEN_SEEDS = {"paper": (1, 2, 3), "smoke": (1,)}
HALF, DOUBLE = "train.actor.hidden_dims=[128,64,32]", "train.actor.hidden_dims=[512,256,128]"
UNEVEN, DASH = ("velocity", "uneven"), ("dash", "flat")


@dataclass(frozen=True)
class Variant:
    """One arm of an open question: ``cells`` trained under OPEN_SETTING with ``overrides``."""

    question: str
    label: str
    cells: tuple[tuple[str, str, str], ...]
    overrides: tuple[str, ...] = ()
    seeds: dict = field(default_factory=lambda: dict(OPEN_SEEDS))

    def run_name(self, task: str, terrain: str, controller: str) -> str:
        """The run directory name (config.run_name of the composed config)."""
        return _composed_run_name((f"+task={task}", f"terrain={terrain}", f"controller={controller}",
                                   *SETTINGS[OPEN_SETTING].overrides, *self.overrides))


@functools.lru_cache(maxsize=None)
def _composed_run_name(overrides: tuple[str, ...]) -> str:
    from a1_softmix.config import compose_config

    return str(compose_config(list(overrides)).run_name)


VARIANTS = (
    Variant("granularity", "weights per leg", ((*UNEVEN, "proposed"), (*DASH, "proposed")),
            ("controller.granularity=leg",), OPEN_SEEDS),
    Variant("granularity", "weights per joint", ((*UNEVEN, "proposed"), (*DASH, "proposed")),
            ("controller.granularity=joint",), OPEN_SEEDS),
    Variant("fourth_controller", "four controllers (+ foot force)",
            ((*UNEVEN, "proposed_foot_force"), (*DASH, "proposed_foot_force")), (), OPEN_SEEDS),
    Variant("size", "half width [128, 64, 32], three controllers", ((*UNEVEN, "proposed"),), (HALF,), OPEN_SEEDS),
    Variant("size", "double width [512, 256, 128], three controllers", ((*UNEVEN, "proposed"),), (DOUBLE,), OPEN_SEEDS),
    Variant("size", "half width [128, 64, 32], four controllers", ((*UNEVEN, "proposed_foot_force"),), (HALF,),
            OPEN_SEEDS),
    Variant("size", "double width [512, 256, 128], four controllers", ((*UNEVEN, "proposed_foot_force"),), (DOUBLE,),
            OPEN_SEEDS),
    Variant("depth", "a head per controller group, the torque head one layer deeper", ((*DASH, "proposed"),),
            ("+actor=group_heads",), OPEN_SEEDS),
)
# Each question's reference arms: the setting's own cells (the paper's network and three
# controllers), and for the network size the four-controller mix at the paper's width.
REFERENCES = {
    "granularity": ((*UNEVEN, "proposed"), (*DASH, "proposed")),
    "fourth_controller": ((*UNEVEN, "proposed"), (*DASH, "proposed")),
    "size": ((*UNEVEN, "proposed"),),
    "depth": ((*DASH, "proposed"),),
}


def open_trainings(scale: str) -> list[tuple[Variant, tuple[str, str, str], int]]:
    """(variant, cell, seed) of every open-question training at this scale."""
    return [(v, c, s) for v in VARIANTS for c in v.cells for s in v.seeds[scale]]
