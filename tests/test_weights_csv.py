"""training_log.WeightsCSV: the training weight record, across resumes."""

from __future__ import annotations

from a1_softmix.training_log import WeightsCSV


def _rows(path):
    return [line.split(",") for line in path.read_text().splitlines()]


def test_writes_a_row_every_n_env_steps(tmp_path):
    p = tmp_path / "weights.csv"
    rec = WeightsCSV(p, ["torque", "pd"], every=100)
    for step in range(1, 301):
        rec(step, [0.25, 0.75])
    assert _rows(p) == [["env_step", "torque", "pd"]] + [[str(s), "0.250000", "0.750000"] for s in (100, 200, 300)]


def test_resume_drops_rows_of_the_interrupted_iteration(tmp_path):
    # 24 env steps per iteration: the run saved iteration 9 (step 240), then collected part of
    # iteration 10 (row 300 is never reached; row 200 is kept, and a row at 250 would go).
    p = tmp_path / "weights.csv"
    first = WeightsCSV(p, ["torque"], every=50)
    for step in range(1, 261):
        first(step, [0.5])
    assert [r[0] for r in _rows(p)[1:]] == ["50", "100", "150", "200", "250"]
    resumed = WeightsCSV(p, ["torque"], every=50, start_step=240)
    for step in range(241, 301):
        resumed(step, [0.1])
    assert _rows(p)[1:] == [["50", "0.500000"], ["100", "0.500000"], ["150", "0.500000"], ["200", "0.500000"],
                            ["250", "0.100000"], ["300", "0.100000"]]


def test_resume_drops_a_last_row_cut_short_and_leaves_no_scratch_file(tmp_path):
    # the interrupted process died mid-row: "2" of "250,0.500000" is all that reached the disk
    p = tmp_path / "weights.csv"
    p.write_text("env_step,torque\n50,0.500000\n100,0.500000\n2")
    WeightsCSV(p, ["torque"], every=50, start_step=240)
    assert _rows(p) == [["env_step", "torque"], ["50", "0.500000"], ["100", "0.500000"]]
    assert sorted(f.name for f in tmp_path.iterdir()) == ["weights.csv"]


def test_a_controller_without_weights_writes_no_file(tmp_path):
    p = tmp_path / "weights.csv"
    rec = WeightsCSV(p, [], every=1)
    rec(1, [])
    assert not p.exists()
