"""Keep every unfinished training resumable across sessions: its last checkpoint into results/.

    python -m experiments.stash [--runs runs/paper] [--out results/in_progress]

A run directory with checkpoints (``model_<it>.pt``) and no summary.json is still training.
Its last checkpoint, its resolved config (``.hydra/config.yaml`` as ``config.yaml``),
``training.csv`` and ``weights.csv`` are copied to ``<out>/<run>/seed<N>/``, replacing what an
earlier stash left there, with a ``RESUME.md`` that gives its iteration, the commits it was
trained at (the checkpoint's ``infos.commits``) and the two commands that continue it; the stash of a run that has since finished is removed (its files
are collected into results/runs/ by ``make reproduce``). Safe to run while the trainings run:
the trainer writes a checkpoint under a temporary name and renames it (``Runner._write``), and a
checkpoint younger than ``SETTLE_S`` seconds is passed over for the one before it all the same
(a run started by older code wrote in place).
To resume: results/in_progress/README.md.
"""

from __future__ import annotations

import argparse
import re
import shutil
import time
from pathlib import Path

SETTLE_S = 10.0


def resume_note(run: Path, ckpt: Path, runs: Path) -> str:
    """RESUME.md of a stashed run: where it stands and how to continue it on a fresh checkout."""
    name = f"{run.parent.name}/{run.name}"
    overrides = run / ".hydra" / "overrides.yaml"
    args = ([ln[2:].strip() for ln in overrides.read_text().splitlines() if ln.startswith("- ")]
            if overrides.exists() else ["<the training's overrides: see config.yaml>"])
    try:  # a checkpoint of a1_softmix.runner (torch only when there is one to read)
        import torch

        infos = torch.load(ckpt, map_location="cpu", weights_only=False).get("infos") or {}
        commits = ", ".join(c[:7] for c in infos.get("commits", [])) or "not recorded"
    except Exception:  # noqa: BLE001  (not a torch file: say so, keep the stash)
        commits = "unknown (the checkpoint could not be read)"
    it = ckpt.stem.split("_")[1]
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


def stash(runs: Path, out: Path) -> list[str]:
    """Copy each unfinished run's resumable state under out/; returns one line per run touched."""
    done = []
    for run in sorted(runs.glob("*/seed*")):
        dst = out / run.parent.name / run.name
        ckpt = last_checkpoint(run)
        if (run / "summary.json").exists():
            if dst.exists():
                shutil.rmtree(dst)
                done.append(f"{run.parent.name}/{run.name}: finished, stash removed")
            continue
        if ckpt is None:
            continue
        if dst.exists():
            shutil.rmtree(dst)
        dst.mkdir(parents=True)
        shutil.copy2(ckpt, dst / ckpt.name)
        for src, name in ((run / ".hydra" / "config.yaml", "config.yaml"), (run / "training.csv", "training.csv"),
                          (run / "weights.csv", "weights.csv")):
            if src.exists():
                shutil.copy2(src, dst / name)
        (dst / "RESUME.md").write_text(resume_note(run, ckpt, runs))
        done.append(f"{run.parent.name}/{run.name}: {ckpt.name}")
    return done


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/paper"))
    ap.add_argument("--out", type=Path, default=Path("results/in_progress"))
    a = ap.parse_args()
    if not a.runs.is_dir():
        raise SystemExit(f"--runs {a.runs}: no such directory")
    for line in stash(a.runs, a.out) or ["nothing in progress"]:
        print(line)


if __name__ == "__main__":
    main()
