"""experiments.profile_batch: the shares of a batch's wall time add up and find the physics."""

import pytest

from experiments.profile_batch import profile


def test_shares_of_the_wall_time_add_up_to_one_and_the_physics_step_is_among_them():
    res = profile("flat", robots=2, steps=3)
    shares = res["share_of_wall"]
    assert set(shares) == {"step_simulation", "joint_io", "base_contact_reads", "rest"}
    assert sum(shares.values()) == pytest.approx(1.0, abs=1e-3)
    assert all(0.0 <= v <= 1.0 for v in shares.values()), shares  # "rest" is 1 - the timed ones: none over-counted
    assert shares["step_simulation"] > 0.05 and shares["joint_io"] > 0 and shares["base_contact_reads"] > 0
    assert res["substeps_per_s"] > 0
