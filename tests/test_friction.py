"""Ground friction: a toe that carries load does not slide (Coulomb), and the policy that
skated on PyBullet's implicit friction cone cannot skate on the default physics."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from a1_softmix.sanity import COL, real_speed
from tests.conftest import sanity_rollout

SKATER = Path(__file__).parent / "fixtures" / "dash_cone_skater_actor.pt"


FIVE_MS = ("env.sim.dt=0.005", "env.sim.decimation=4")  # the step the fixture was trained at


def _slip_and_speed(*overrides: str) -> tuple[float, float]:
    trace, valid = sanity_rollout(SKATER, *overrides, seconds=6.0, robots=2)
    slip = trace[..., COL["slip_sum"]][valid].sum() / trace[..., COL["stance"]][valid].sum()
    speed = real_speed(trace[..., [COL["x"], COL["y"]]], valid, 0.02)
    return float(slip), float(np.nanmean(speed))


def test_the_cone_skater_neither_slides_nor_skates_under_pyramid_friction():
    slip, speed = _slip_and_speed(*FIVE_MS)
    assert slip < 1.0 and speed < 5.0  # measured: 0.79 m/s mean (0.04-0.09 median), 4.3 m/s


def test_the_cone_skater_slides_and_skates_on_the_implicit_cone():
    """The mechanism the fixture stands for: on enableConeFriction=1 its toes slide at
    metres per second while loaded, and it covers more than 6 m of ground a second."""
    slip, speed = _slip_and_speed("env.sim.cone_friction=true", *FIVE_MS)
    assert slip > 2.0 and speed > 6.0  # measured: 3.2 m/s, 8.3 m/s


def test_toe_slip_reports_coulomb_figures_per_load_bin():
    """experiments.toe_slip on the skater at the 5 ms step and pyramid friction: loaded toes
    barely slip (measured: 0.14 m/s median above 200 N over 4 s)."""
    from experiments.render import make_cfg
    from experiments.toe_slip import measure

    cfg = make_cfg("dash", "flat", "proposed", ["env.sim.visual_shapes=false", *FIVE_MS])
    out = measure(cfg, str(SKATER), 3.0, 0)
    assert out["toe_contact_points"] > 20
    loaded = [v for k, v in out.items() if k.startswith("normal 200")]
    assert loaded and loaded[0]["slip_median_m_s"] < 0.5 and loaded[0]["friction_over_normal_median"] < 5.0
