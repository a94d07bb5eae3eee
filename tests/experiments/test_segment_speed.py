"""experiments.probes.segment_speed: s/it over iteration ranges, on hand-made logging times."""

import numpy as np
import pytest

from experiments.probes.segment_speed import parse_range, segment_s_per_it


def test_seconds_per_iteration_over_a_range_leave_out_the_pause_of_a_resume():
    # iterations 0-4 at 2 s each, then a 600 s stop, then 5-7 at 4 s each
    t = np.array([[0, 0], [2, 1], [4, 2], [6, 3], [8, 4], [608, 5], [612, 6], [616, 7]], float)
    assert segment_s_per_it(t, 0, 4) == (2.0, 4)
    assert segment_s_per_it(t, 5, 7) == (4.0, 2)
    s, n = segment_s_per_it(t, 0, 7)  # the 600 s step is not counted
    assert n == 6 and s == pytest.approx((8 + 8) / 6)


def test_a_range_without_timed_iterations_and_a_bad_range_are_refused():
    t = np.array([[0, 0], [2, 1]], float)
    with pytest.raises(ValueError, match="no timed iteration"):
        segment_s_per_it(t, 5, 9)
    with pytest.raises(SystemExit, match="LO-HI"):
        parse_range("9-5")
    assert parse_range("1000-1064") == (1000, 1064)


def test_iterations_redone_after_a_resume_from_an_earlier_checkpoint_count_once():
    # 0-3 at 2 s, killed; resumed from iteration 1 after 300 s, redoing 2-3 at 5 s, then 4 at 5 s
    t = np.array([[0, 0], [2, 1], [4, 2], [6, 3], [306, 2], [311, 3], [316, 4]], float)
    s, n = segment_s_per_it(t, 0, 4)
    # kept: 0 (0 s), 1 (2 s), 2 (306 s), 3 (311 s), 4 (316 s): steps 2, 304 (a gap), 5, 5
    assert n == 3 and s == pytest.approx(12 / 3)
