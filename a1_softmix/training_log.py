"""What a training writes as it goes: one progress bar, training.csv, weights.csv, and
TensorBoard's event files.

rsl-rl 5.5.1 takes its logging back end from ``cfg["logger"]``: a dict whose
``class_name`` names a ``LogWriter`` subclass, built with the other keys (deep-copied:
``Progress`` passes through as itself). ``IterationLog`` is that back end: it writes every
scalar to TensorBoard as rsl-rl's own "tensorboard" writer does, and when an iteration's
last always-written scalar arrives (``Perf/learning_time``, after the PPO update) it hands
the iteration to ``Progress``: a training.csv row, the bar, and the runner's callback.
"""

from __future__ import annotations

import csv
import os
import statistics
import sys
from pathlib import Path
from typing import Callable

from rsl_rl.utils.log_writer import LogWriter
from tqdm import tqdm

# Logger.log's scalars after the update; Perf/learning_time is the last it always writes
# (Train/* follow only once an episode has finished).
ITERATION_DONE_TAG = "Perf/learning_time"


def progress_bar(**kwargs) -> tqdm:
    """A tqdm bar; redrawn at most every 30 s when stderr is a log file, not a terminal."""
    tty = sys.stderr.isatty()
    return tqdm(dynamic_ncols=True, mininterval=0.5 if tty else 30.0, **kwargs)


def restart_csv(path: Path, header: list[str], keep) -> None:
    """Rewrite a per-step CSV with ``header`` and only the rows whose first column (an int)
    passes ``keep``: on resume, the rows of the interrupted, unsaved part go, and so does a last
    row cut short by the interruption (fewer fields than the file's header). Written to a
    temporary file and renamed over the old one, so an interruption here loses no history."""
    rows, width = [], None
    if path.exists():
        with path.open(newline="") as f:
            found = list(csv.reader(f))
        width, rows = (len(found[0]), found[1:]) if found else (None, [])
    tmp = path.with_name(path.name + ".tmp")
    with tmp.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(r for r in rows if r and len(r) == width and r[0].isdigit() and keep(int(r[0])))
    os.replace(tmp, path)


class WeightsCSV:
    """Appends the robots' mean mixing weights every ``every`` env steps.

    On resume from env step ``start_step``, rows after it are dropped: they came from the
    part of an iteration that was interrupted before its checkpoint, and will be redone.
    """

    def __init__(self, path: Path, names: list[str], every: int, start_step: int = 0):
        self.path, self.names, self.every = Path(path), names, every
        if not names:
            return
        restart_csv(self.path, ["env_step", *names], lambda first: first <= start_step)

    def __call__(self, step: int, means) -> None:
        if self.names and step % self.every == 0:
            with self.path.open("a", newline="") as f:
                csv.writer(f).writerow([step, *[f"{m:.6f}" for m in means]])


class TrainingCSV:
    """One row per PPO iteration: reward, episode length, action std, learning rate, losses
    and the iteration's collection and learning time (the data of the action-std figure,
    small enough for results/, unlike TensorBoard's event files).

    On resume from iteration ``start``, rows from it on are dropped: they belong to the part
    of the run that was interrupted before its checkpoint, and will be redone.
    """

    LOSSES = ("value", "surrogate", "entropy", "bounds")
    HEADER = ["iteration", "mean_reward", "mean_episode_length", "action_std", "learning_rate",
              *(f"loss_{k}" for k in LOSSES), "collect_s", "learn_s"]
    # column -> the TensorBoard tag rsl-rl's Logger writes it under
    TAGS = {"mean_reward": "Train/mean_reward", "mean_episode_length": "Train/mean_episode_length",
            "action_std": "Policy/mean_std", "learning_rate": "Loss/learning_rate",
            **{f"loss_{k}": f"Loss/{k}" for k in LOSSES},
            "collect_s": "Perf/collection_time", "learn_s": "Perf/learning_time"}

    def __init__(self, path: Path, start: int = 0):
        self.path = Path(path)
        restart_csv(self.path, self.HEADER, lambda first: first < start)

    def write(self, it: int, columns: dict) -> None:
        """columns: HEADER name -> value (missing: empty cell)."""
        row = [it, *(columns.get(c, "") for c in self.HEADER[1:])]
        with self.path.open("a", newline="") as f:
            csv.writer(f).writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])


class Progress:
    """Where a training's iterations go once logged: training.csv, the bar, the per-iteration
    timers and a callback. The episode buffers (``rewbuffer``, ``lenbuffer`` of rsl-rl's
    Logger) give the mean reward at the moment the iteration ends."""

    def __init__(self):
        self.times: list[tuple[float, float]] = []  # (collect_s, learn_s) of each iteration this session
        self.csv: TrainingCSV | None = None
        self.bar: tqdm | None = None
        self.episodes = None  # rsl-rl's Logger (its rewbuffer and lenbuffer)
        self.after_iteration: Callable[[int], None] | None = None

    def __deepcopy__(self, memo):  # rsl-rl deep-copies cfg["logger"]: stay one object
        return self

    def iteration_done(self, it: int, scalars: dict[str, float]) -> None:
        self.times.append((float(scalars.get("Perf/collection_time", 0.0)), float(scalars.get("Perf/learning_time", 0.0))))
        rew = list(getattr(self.episodes, "rewbuffer", []))
        lens = list(getattr(self.episodes, "lenbuffer", []))
        if self.csv is not None:
            cols = {c: float(scalars[t]) for c, t in TrainingCSV.TAGS.items() if t in scalars}
            cols["mean_reward"] = statistics.mean(rew) if rew else ""
            cols["mean_episode_length"] = statistics.mean(lens) if lens else ""
            self.csv.write(it, cols)
        if self.bar is not None:
            if rew:
                self.bar.set_postfix({"reward": f"{statistics.mean(rew):.2f}", "ep_len": f"{statistics.mean(lens):.0f}"},
                                     refresh=False)
            self.bar.update(1)
        if self.after_iteration is not None:
            self.after_iteration(it)


    def speed(self, substeps_per_iteration: int) -> dict:
        """This session's speed from rsl-rl's per-iteration collection and learning times (an
        iteration's save and logging are not in them). ``substeps_per_s``: robot physics
        substeps per second of collection (num_envs x num_steps_per_env x decimation per
        iteration)."""
        collect, learn = [c for c, _ in self.times], [le for _, le in self.times]
        total = [c + le for c, le in self.times]

        def mean(xs):
            return round(statistics.fmean(xs), 4) if xs else None

        rate = substeps_per_iteration * len(collect) / sum(collect) if collect and sum(collect) > 0 else None
        return {"s_per_it": mean(total), "s_per_it_last100": mean(total[-100:]), "collect_s_per_it": mean(collect),
                "learn_s_per_it": mean(learn), "substeps_per_s": round(rate, 1) if rate else None,
                "iterations_timed": len(self.times)}


class IterationLog(LogWriter):
    """rsl-rl's log writer: TensorBoard event files, and each finished iteration to ``progress``."""

    def __init__(self, log_dir: str, progress: Progress):
        from torch.utils.tensorboard import SummaryWriter

        self.tb = SummaryWriter(log_dir=log_dir, flush_secs=10)
        self.progress = progress
        self._scalars: dict[str, float] = {}

    def add_scalar(self, tag: str, scalar_value, global_step: int) -> None:
        self.tb.add_scalar(tag, scalar_value, global_step)
        self._scalars[tag] = float(scalar_value)
        if tag == ITERATION_DONE_TAG:
            scalars, self._scalars = self._scalars, {}
            self.progress.iteration_done(global_step, scalars)

    def stop(self) -> None:
        self.tb.close()
