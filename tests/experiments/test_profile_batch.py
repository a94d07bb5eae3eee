"""experiments.probes.profile_batch: the shares of a batch's wall time are not over-counted and find the physics."""

from experiments.probes.profile_batch import profile


def test_no_share_of_the_wall_time_is_over_counted_and_the_physics_step_is_among_them():
    res = profile("flat", robots=2, steps=3)
    shares = res["share_of_wall"]
    assert set(shares) == {"step_simulation", "joint_io", "base_contact_reads", "rest"}
    # "rest" is 1 minus the timed shares, so they add up by construction; what can fail is
    # over-counting (a timed share above the wall time makes "rest" negative)
    assert all(0.0 <= v <= 1.0 for v in shares.values()), shares
    assert shares["step_simulation"] > 0.05 and shares["joint_io"] > 0 and shares["base_contact_reads"] > 0
    assert res["substeps_per_s"] > 0
