"""experiments.probes.side_by_side_speed: the windows two runs shared, on hand-made logging times."""

import numpy as np

from experiments.probes.side_by_side_speed import overlap, windows


def test_a_gap_longer_than_the_limit_splits_the_logging_times_into_windows():
    t = np.array([0.0, 5.0, 10.0, 500.0, 505.0])
    assert windows(t, gap=120.0) == [(0.0, 10.0), (500.0, 505.0)]


def test_only_the_time_both_runs_were_logging_counts_as_side_by_side():
    a = [(0.0, 100.0), (200.0, 300.0)]
    b = [(50.0, 250.0)]
    assert overlap(a, b) == [(50.0, 100.0), (200.0, 250.0)]
    assert overlap([(0.0, 10.0)], [(10.0, 20.0)]) == []  # touching is not sharing
