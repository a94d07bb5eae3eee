"""training.csv for runs started before the trainer wrote it, from their TensorBoard events."""

from __future__ import annotations

import csv
from pathlib import Path

from a1_softmix.training_log import TrainingCSV


def training_csv_from_tensorboard(run_dir: Path) -> Path | None:
    """Write <run_dir>/training.csv from the run's TensorBoard events. Columns as
    TrainingCSV; None if there are no events."""
    events = sorted(Path(run_dir).glob("events.out.tfevents*"))
    if not events:
        return None
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = TrainingCSV.TAGS
    cols: dict[str, dict[int, float]] = {c: {} for c in tags}
    for ev in events:  # a resumed run has one file per session; later ones win
        acc = EventAccumulator(str(ev), size_guidance={"scalars": 0})
        acc.Reload()
        have = set(acc.Tags().get("scalars", []))
        for col, tag in tags.items():
            if tag in have:
                cols[col].update({e.step: e.value for e in acc.Scalars(tag)})
    steps = sorted(set().union(*cols.values()))
    path = Path(run_dir) / "training.csv"
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TrainingCSV.HEADER)
        for it in steps:
            w.writerow([it, *(f"{cols[c][it]:.6g}" if it in cols[c] else "" for c in TrainingCSV.HEADER[1:])])
    return path
