"""experiments/probes/by_command.py: an evaluation's episodes grouped by commanded forward speed."""

from __future__ import annotations

import pandas as pd
import pytest

from experiments.probes import by_command as B


def test_episodes_fall_into_right_closed_bins_of_the_commanded_vx_with_their_fall_rate_and_means(tmp_path):
    ep = pd.DataFrame({"cmd_vx": [0.3, 0.7, 0.71, 1.2, 1.6, 1.5],
                       "fell": [False, False, True, True, False, True],
                       "return": [58.0, 56.0, 40.0, 30.0, 50.0, 20.0],
                       "mean_vx": [0.3, 0.6, 0.5, 0.9, 1.5, 0.7]})
    t = B.by_command(ep)
    assert t.episodes.tolist() == [2, 1, 3]             # 0.3 and 0.7 | 0.71 | 1.2, 1.6, 1.5
    assert t.fall_rate.tolist() == pytest.approx([0.0, 1.0, 2 / 3])
    assert t.mean_return.tolist() == pytest.approx([57.0, 40.0, 100 / 3])
    assert t.mean_vx.tolist() == pytest.approx([0.45, 0.5, 1.0333333])
    d = tmp_path / "eval"
    d.mkdir()
    ep.to_csv(d / "episodes.csv", index=False)
    assert B.main([str(d)])[str(d)].episodes.sum() == 6
    png = tmp_path / "falls.png"
    B.main([str(d), str(d), "--plot", str(png), "--labels", "a", "b"])
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(SystemExit, match=r"--labels: give 2 labels"):
        B.main([str(d), str(d), "--labels", "a"])
    with pytest.raises(SystemExit, match=r"nowhere/episodes\.csv: no such file"):
        B.main([str(tmp_path / "nowhere")])
