"""The legacy table of STATUS.md: numbers from the run files, written between its markers."""

from __future__ import annotations

import json
from pathlib import Path

from experiments.report import legacy as L
from experiments.report.runs import load_metrics


def _eval(root: Path, run: str, seed: int, tag: str = "none", **kw) -> None:
    d = root / run / f"seed{seed}" / "eval" / tag
    d.mkdir(parents=True)
    m = {"mean_return": 0.0, "fall_rate": 0.0, "mean_vx": 0.5, "ablation": "none", "command": None,
         "eval_seed": 12345, "commit": "abc", **kw}
    (d / "metrics.json").write_text(json.dumps(m))


def _row(df, cell: str) -> dict:
    return df.set_index("cell").loc[cell].to_dict()


def test_legacy_table_sets_seed_1_beside_the_legacy_run_and_averages_the_mpc_eval_seeds(tmp_path):
    old, new = tmp_path / "legacy", tmp_path / "now"
    _eval(old, "velocity_flat_proposed", 1, mean_return=40.0, mean_vx=0.25, fall_rate=0.5)
    _eval(new, "velocity_flat_proposed", 1, mean_return=50.0, mean_vx=0.9, fall_rate=1 / 64)
    _eval(new, "velocity_flat_proposed", 2, mean_return=60.0)  # seed 2 is not the legacy run's twin
    _eval(old, "velocity_flat_mpc", 1, mean_return=57.0)
    _eval(new, "velocity_flat_mpc", 1, mean_return=57.0, fall_rate=0.0)
    _eval(new, "velocity_flat_mpc", 1, "none_seed7", mean_return=54.0, fall_rate=0.25, eval_seed=7)
    _eval(old, "velocity_flat_joint_pd", 1, mean_return=46.0)
    df = L.legacy_table(load_metrics(old), load_metrics(new))

    assert list(df.cell) == [f"{t} / {g} / {c}" for t, g, c in L.CAUSES]
    p = _row(df, "velocity / flat / proposed")
    assert p["legacy"] == "40.00 (vx 0.25 m/s, 50.0% falls)"
    assert p["now"] == "50.00 (vx 0.90 m/s, 1.6% falls)"  # 1/64 = 1.6%
    assert p["cause"] == L.CAUSES[("velocity", "flat", "proposed")]
    # (57 + 54) / 2 = 55.5, falls (0 + 25%) / 2 = 12.5%
    mpc = _row(df, "velocity / flat / mpc")
    assert mpc["legacy"] == "57.00 (vx 0.50 m/s, 0.0% falls; eval seed 12345)"
    assert mpc["now"] == "55.50 (vx 0.50 m/s, 12.5% falls; mean of 2 eval seeds, 54.00-57.00)"
    # a cell with no run today has no cause to name
    assert _row(df, "velocity / flat / joint_pd")["now"] == "not run"
    assert _row(df, "velocity / flat / joint_pd")["cause"] == "—"


def test_legacy_table_marks_a_policy_that_breaks_a_sanity_bound(tmp_path):
    old, new = tmp_path / "legacy", tmp_path / "now"
    _eval(old, "dash_flat_proposed", 1, mean_return=398.0, mean_vx=10.8)
    _eval(new, "dash_flat_proposed", 1, mean_return=216.0, mean_vx=5.6, real_speed_m_s=5.9,
          joint_speed_p99_rad_s=21.0, penetration_p99_m=0.01, energy_excess_max_j=0.1)
    now = _row(L.legacy_table(load_metrics(old), load_metrics(new)), "dash / flat / proposed")["now"]
    assert now.startswith("216.00† ")  # 5.9 m/s > the 4 m/s bound


def test_write_into_replaces_only_what_lies_between_the_markers(tmp_path):
    status = tmp_path / "STATUS.md"
    status.write_text(f"# Status\n\nbefore\n{L.BEGIN}\nold table\n{L.END}\nafter\n")
    assert L.write_into(status, "| new |\n")
    assert status.read_text() == f"# Status\n\nbefore\n{L.BEGIN}\n| new |\n{L.END}\nafter\n"
    assert L.write_into(status, "| newer |\n")  # idempotent: the markers stay
    assert status.read_text().count(L.BEGIN) == 1 and "| new |" not in status.read_text()


def test_write_into_leaves_a_file_without_markers_untouched(tmp_path):
    status = tmp_path / "STATUS.md"
    status.write_text("# Status\n\nhand-written only\n")
    assert not L.write_into(status, "| new |\n")
    assert status.read_text() == "# Status\n\nhand-written only\n"
    assert not L.write_into(tmp_path / "missing.md", "| new |\n")
