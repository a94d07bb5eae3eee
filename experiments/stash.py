"""Keep every unfinished training resumable across sessions: its last checkpoint into results/.

    python -m experiments.stash [--runs runs/paper] [--out results/in_progress] [--every-min 30]

A run directory with checkpoints (``model_<it>.pt``) and no summary.json is still training.
Its last checkpoint, its resolved config (``.hydra/config.yaml`` as ``config.yaml``),
``training.csv`` and ``weights.csv`` are copied to ``<out>/<run>/seed<N>/``, replacing what an
earlier stash left there, with a ``RESUME.md`` that gives its iteration, the commits it was
trained at (the checkpoint's ``infos.commits``) and the two commands that continue it; the stash of a run that has since finished is removed (its files
are collected into results/runs/ by ``make reproduce``). Safe to run while the trainings run:
the trainer writes a checkpoint under a temporary name and renames it (``Runner._write``), and a
checkpoint younger than ``SETTLE_S`` seconds is passed over for the one before it all the same
(a run started by older code wrote in place).

The repository carries the stash, so it stays light: a stash holds one checkpoint (the latest),
and is rewritten only once the training has run ``--every-min`` minutes (default 30) past the
stashed checkpoint, measured between the two checkpoints' modification times (the trainer's
clock, not the time this script runs): run it as often as you like, or after every checkpoint
(``stash_run``), and at most two checkpoints an hour enter the history.
To resume: results/in_progress/README.md.
"""

from __future__ import annotations

import argparse
import re
import shutil
import time
from pathlib import Path

SETTLE_S = 10.0
EVERY_S = 30 * 60.0  # training seconds between two stashes of one run


def resume_note(run: Path, ckpt: Path, runs: Path) -> str:
    """RESUME.md of a stashed run: where it stands and how to continue it on a fresh checkout."""
    name = f"{run.parent.name}/{run.name}"
    overrides = run / ".hydra" / "overrides.yaml"
    args = ([ln[2:].strip() for ln in overrides.read_text().splitlines() if ln.startswith("- ")]
            if overrides.exists() else ["<the training's overrides: see config.yaml>"])
    try:  # a checkpoint of a1_softmix.runner, read as data (torch only when there is one to read)
        from a1_softmix import checkpoints

        infos = checkpoints.load(ckpt).get("infos") or {}
        commits = ", ".join(c[:7] for c in infos.get("commits", [])) or "not recorded"
    except Exception as e:  # noqa: BLE001  (not a torch file, or an unsafe one: say so, keep the stash)
        commits = f"unknown (the checkpoint could not be read: {str(e).splitlines()[0][:160]})"
    it = iteration(ckpt)
    dst = f"{runs.as_posix()}/{name}"
    return (f"# {name} at iteration {it}\n\n"
            f"Checkpoint `{ckpt.name}`, trained at commits {commits}.\n"
            f"To continue (`make test` once builds .venv):\n\n```bash\n"
            f"mkdir -p {dst} && cp results/in_progress/{name}/* {dst}/\n"
            f"python -m a1_softmix.train {' '.join(args)}   # finds the checkpoint and resumes\n```\n")


def last_checkpoint(run: Path, settle_s: float = SETTLE_S) -> Path | None:
    """The model_<it>.pt with the highest iteration in ``run`` not written in the last
    ``settle_s`` seconds, or None."""
    now = time.time()
    found = [(int(m.group(1)), p) for p in run.glob("model_*.pt")
             if (m := re.fullmatch(r"model_(\d+)\.pt", p.name)) and now - p.stat().st_mtime >= settle_s]
    return max(found)[1] if found else None


def iteration(ckpt: Path) -> int:
    """The iteration in a checkpoint's name (``model_<it>.pt``)."""
    return int(ckpt.stem.split("_")[1])


def stashed_checkpoint(dst: Path) -> Path | None:
    """The checkpoint an earlier stash left in ``dst`` (the highest iteration), or None."""
    return last_checkpoint(dst, settle_s=0.0) if dst.is_dir() else None


def due(ckpt: Path, stashed: Path | None, every_s: float = EVERY_S) -> bool:
    """Whether ``ckpt`` replaces the stashed checkpoint: none is stashed, or ``ckpt`` was written
    at least ``every_s`` seconds after it (copy2 keeps the stashed file's modification time)."""
    if stashed is None:
        return True
    return ckpt.stat().st_mtime - stashed.stat().st_mtime >= every_s


def stash_run(run: Path, dst: Path, runs: Path, every_s: float = EVERY_S) -> str | None:
    """Stash one run directory (``runs/<name>/seed<N>``) into ``dst``: its latest settled checkpoint
    alone, with config.yaml, training.csv, weights.csv and RESUME.md, when ``due``; removes the
    stash of a finished run (summary.json). Returns the line to print, or None if nothing changed.
    The hook a trainer calls after writing a checkpoint."""
    name = f"{run.parent.name}/{run.name}"
    if (run / "summary.json").exists():
        if dst.exists():
            shutil.rmtree(dst)
            return f"{name}: finished, stash removed"
        return None
    ckpt = last_checkpoint(run)
    if ckpt is None:
        return None
    stashed = stashed_checkpoint(dst)
    if stashed is not None and stashed.name == ckpt.name:
        return None
    if stashed is not None and iteration(ckpt) < iteration(stashed):
        # a run started again from scratch beside a stash that was never restored: the stash is
        # the further training, so it is never replaced by an earlier checkpoint
        return (f"{name}: {stashed.name} kept: the run's {ckpt.name} is behind it (python -m experiments.restore"
                f" puts the stash back; delete {dst} to stash the new run)")
    if not due(ckpt, stashed, every_s):
        return f"{name}: {stashed.name} kept ({ckpt.name} is under {every_s / 60:g} min of training later)"
    # written beside the old stash, then swapped in: an interrupted copy never loses the old one
    tmp, old = dst.with_name(dst.name + ".tmp"), dst.with_name(dst.name + ".old")
    for d in (tmp, old):
        if d.exists():
            shutil.rmtree(d)
    tmp.mkdir(parents=True)
    shutil.copy2(ckpt, tmp / ckpt.name)
    for src, fname in ((run / ".hydra" / "config.yaml", "config.yaml"), (run / "training.csv", "training.csv"),
                       (run / "weights.csv", "weights.csv")):
        if src.exists():
            shutil.copy2(src, tmp / fname)
    (tmp / "RESUME.md").write_text(resume_note(run, ckpt, runs))
    if dst.exists():
        dst.rename(old)
    tmp.rename(dst)
    if old.exists():
        shutil.rmtree(old)
    return f"{name}: {ckpt.name}"


def stash(runs: Path, out: Path, every_s: float = EVERY_S) -> list[str]:
    """``stash_run`` over every ``runs/<name>/seed<N>`` into ``out/<name>/seed<N>``; one line per run touched."""
    lines = [stash_run(run, out / run.parent.name / run.name, runs, every_s) for run in sorted(runs.glob("*/seed*"))]
    return [ln for ln in lines if ln]


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/paper"))
    ap.add_argument("--out", type=Path, default=Path("results/in_progress"))
    ap.add_argument("--every-min", type=float, default=EVERY_S / 60,
                    help="minutes of training between two stashes of one run (0: every time)")
    a = ap.parse_args(argv)
    if a.every_min < 0:
        raise SystemExit(f"error: --every-min={a.every_min:g}: must be >= 0 (minutes)")
    if not a.runs.is_dir():
        raise SystemExit(f"--runs {a.runs}: no such directory")
    for line in stash(a.runs, a.out, a.every_min * 60) or ["nothing in progress"]:
        print(line)


if __name__ == "__main__":
    main()
