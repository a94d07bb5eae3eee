"""Evaluation metrics on hand-made traces."""

import numpy as np

from a1_softmix.metrics import air_times, first_episode_mask, flight_steps, rmse, running_air_time


def test_first_episode_mask_stops_after_each_robots_first_done():
    done = np.array([[0, 0], [1, 0], [0, 0], [0, 1]], bool)
    np.testing.assert_array_equal(first_episode_mask(done), [[1, 1], [1, 1], [0, 1], [0, 1]])


def test_air_times_count_only_flights_that_end_in_touchdown():
    # one robot, foot 0: contact, 2 steps air, contact, 1 step air (never lands)
    c = np.zeros((6, 1, 4), bool)
    c[:, 0, 0] = [1, 0, 0, 1, 0, 0][:6]
    c[5, 0, 0] = False
    c[:, 0, 1] = True  # always down: no flights
    assert air_times(c, 0.02) == [0.04]


def test_air_time_before_the_first_contact_is_not_a_flight():
    c = np.zeros((4, 1, 4), bool)
    c[:, 0, 2] = [0, 0, 1, 1]
    assert air_times(c, 0.02) == []


def test_air_times_stop_at_the_end_of_each_robots_first_episode():
    # foot 0: contact, 3 steps air, contact at step 4; the episode ended after step 2 (a fall),
    # and the steps after it belong to the reset robot: no flight of this episode lands
    c = np.zeros((6, 1, 4), bool)
    c[:, 0, 0] = [1, 0, 0, 0, 1, 1]
    valid = np.array([[1], [1], [1], [0], [0], [0]], bool)
    assert air_times(c, 0.02) == [0.06]
    assert air_times(c, 0.02, valid) == []


def test_flight_steps_are_the_gaps_between_contacts():
    # up 2 (before any contact: no flight), down, up 3, down down, up 1, down, up 2 (no touchdown)
    c = [0, 0, 1, 0, 0, 0, 1, 1, 0, 1, 0, 0]
    assert flight_steps(np.array(c, bool)) == [3, 1]
    assert flight_steps(np.zeros(5, bool)) == [] and flight_steps(np.ones(5, bool)) == []
    assert flight_steps(np.array([], bool)) == []


def test_running_air_time_resets_at_contact():
    c = np.zeros((4, 1, 4), bool)
    c[:, 0, 0] = [1, 0, 0, 1]
    np.testing.assert_allclose(running_air_time(c, 0.5)[:, 0, 0], [0.0, 0.5, 1.0, 0.0])


def test_rmse_over_masked_entries():
    err = np.array([3.0, 4.0, 100.0])
    assert rmse(err, np.array([True, True, False])) == np.sqrt(12.5)
