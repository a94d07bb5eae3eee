"""Put the repository's runs back where the pipeline works on them, so that on a fresh clone
``make reproduce`` carries on from what results/ holds instead of training it all again.

    python -m experiments.restore [--results results] [--runs runs/paper]

- Every collected run, ``results/runs/<run>/seed<N>/`` (a finished training with its policy,
  summary and evaluations, or the MPC's evaluations), is copied into ``runs/paper/<run>/seed<N>/``
  file by file, keeping any file already there. The trainer counts a run whose summary.json
  records all its iterations as finished (``train.finished_record``), and an evaluation whose
  metrics.json carries the same fingerprint is skipped, so neither is done again.
- Every stash, ``results/in_progress/<run>/seed<N>/`` (``experiments.stash``), puts its
  checkpoint and logs back, unless the run there already has a checkpoint as new or a
  summary.json; the training then resumes from it.
A run directory that is training (checkpoints or a training.csv, no summary.json) is left as it is.
The inverse of ``experiments.reproduce.collect`` and ``experiments.stash``.
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from a1_softmix.checkpoints import checkpoints


def newest_iteration(run: Path) -> int:
    """The highest iteration of the run's model_<it>.pt files, -1 for none."""
    found = checkpoints(run)
    return found[-1][0] if found else -1


def is_training(run: Path) -> bool:
    """A run directory a training is writing: a checkpoint or a training.csv, no summary.json
    (a training's first checkpoint comes 50 iterations after its training.csv)."""
    return (newest_iteration(run) >= 0 or (run / "training.csv").exists()) and not (run / "summary.json").exists()


def restore_collected(src: Path, dst: Path) -> int:
    """Copy a collected run (src) into dst, keeping files dst has; returns files copied.
    A dst that is training is not touched (-1). summary.json goes first, so a restore cut short
    leaves a folder that the next restore completes, not one that looks like a training."""
    if is_training(dst):
        return -1
    n = 0
    for f in sorted((p for p in src.rglob("*") if p.is_file()), key=lambda p: (p.name != "summary.json", p)):
        to = dst / f.relative_to(src)
        if not to.exists():
            to.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, to)
            n += 1
    return n


def restore_stash(src: Path, dst: Path) -> int | None:
    """Put a stash (src) back into dst; returns its iteration, or None where dst is finished or
    has a checkpoint as new."""
    it = newest_iteration(src)
    if it < 0 or (dst / "summary.json").exists() or newest_iteration(dst) >= it:
        return None
    dst.mkdir(parents=True, exist_ok=True)
    for f in src.iterdir():
        if f.is_file() and f.name != "RESUME.md":
            shutil.copy2(f, dst / f.name)
    return it


def restore(results: Path, runs: Path) -> list[str]:
    """Restore every collected run and stash of results/ into runs/; one line per run touched."""
    lines = []
    for src in sorted((results / "runs").glob("*/seed*")):
        dst = runs / src.parent.name / src.name
        n = restore_collected(src, dst)
        if n < 0:
            lines.append(f"kept {dst}: it is training")
        elif n:
            lines.append(f"restored {dst} ({n} files)")
    for src in sorted((results / "in_progress").glob("*/seed*")):
        dst = runs / src.parent.name / src.name
        it = restore_stash(src, dst)
        lines.append(f"kept {dst}: it is as far or finished" if it is None
                     else f"restored {dst} at iteration {it} (the training resumes from it)")
    return lines


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--results", type=Path, default=Path("results"))
    ap.add_argument("--runs", type=Path, default=Path("runs/paper"))
    a = ap.parse_args(argv)
    if not (a.results / "runs").is_dir():
        ap.error(f"--results {a.results}: no runs/ folder in it (give the repository's results/)")
    lines = restore(a.results, a.runs)
    print("\n".join(lines) if lines else f"nothing to restore: {a.runs} already holds what {a.results} has")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
