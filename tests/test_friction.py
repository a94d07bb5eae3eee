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
