"""rsl-rl's OnPolicyRunner with a progress bar instead of its per-iteration text block,
checkpoints found by iteration, and a weights CSV (the data of the paper's figs. 3-4)."""

from __future__ import annotations

import contextlib
import copy
import csv
import inspect
import io
import os
import re
import signal
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

import torch

from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils.logger import Logger
from tqdm import tqdm


def progress_bar(**kwargs) -> tqdm:
    """A tqdm bar; redrawn at most every 30 s when stderr is a log file, not a terminal."""
    tty = sys.stderr.isatty()
    return tqdm(dynamic_ncols=True, mininterval=0.5 if tty else 30.0, **kwargs)


class _ProgressLogger(Logger):
    """Logger whose console output is one tqdm bar: iteration, ETA, mean reward."""

    bar: tqdm | None = None
    times: list[tuple[float, float]]  # (collect_s, learn_s) of each iteration of this session

    csv: "TrainingCSV | None" = None
    after_iteration: "Callable[[int], None] | None" = None  # called once an iteration is logged

    def log(self, it, *args, **kwargs):  # noqa: D401 - same signature as Logger.log
        a = inspect.signature(Logger.log).bind(self, it, *args, **kwargs).arguments
        self.times.append((float(a["collect_time"]), float(a["learn_time"])))
        if self.csv is not None:
            self.csv.write(it, a, self.rewbuffer, self.lenbuffer)
        with contextlib.redirect_stdout(io.StringIO()):
            super().log(it, *args, **kwargs)
        if self.bar is not None:
            postfix = {}
            if len(self.rewbuffer):
                postfix["reward"] = f"{statistics.mean(self.rewbuffer):.2f}"
                postfix["ep_len"] = f"{statistics.mean(self.lenbuffer):.0f}"
            self.bar.set_postfix(postfix, refresh=False)
            self.bar.update(1)
        if self.after_iteration is not None:
            self.after_iteration(it)


class Runner(OnPolicyRunner):
    """Adds a progress bar and keeps the training wall time across resumes (in the
    checkpoint's ``infos``)."""

    def __init__(self, env, train_cfg: dict, log_dir: str | None, device: str = "cpu"):
        super().__init__(env, train_cfg, log_dir, device)
        self.logger.__class__ = _ProgressLogger  # same state, quieter console
        self.logger.times = []
        self.loadavg_at_start = [round(x, 2) for x in os.getloadavg()]  # 1, 5, 15 min
        self.wall_s_before = 0.0  # training wall time of earlier sessions of this run
        self.commits: list[str] = []  # the code commit of every session of this run, oldest first
        self.recipe: str | None = train_cfg.get("recipe")  # conf/train/<recipe>.yaml, kept in infos
        self.setup: dict | None = train_cfg.get("setup")  # recipe and physics (train.training_setup)
        self._t0 = time.time()
        # Rollouts run a tiny MLP: one thread, so no idle OpenMP thread spins on a core
        # the physics workers need. The PPO update gets them all back.
        self._learn_threads = torch.get_num_threads()
        torch.set_num_threads(1)
        update = self.alg.update

        def update_with_threads(*args, **kwargs):
            torch.set_num_threads(self._learn_threads)
            try:
                return update(*args, **kwargs)
            finally:
                torch.set_num_threads(1)

        self.alg.update = update_with_threads
        # The state after the last iteration this session finished, for an interrupt: the live
        # networks may be halfway through the next update, and current_learning_iteration names
        # the resumed iteration before that iteration has run.
        self.last_done: tuple[int, dict, dict] | None = None
        self.logger.after_iteration = self._keep_last_done

    def _keep_last_done(self, it: int) -> None:
        # ~2 MB of tensors: about 1 ms
        self.last_done = (it, copy.deepcopy(self.alg.save()), self._episode_stats())

    def _episode_stats(self) -> dict:
        """The logger's last 100 finished episodes (return, length in policy steps).

        Kept in the checkpoint because a resumed run resets every robot: for the first
        episode length of iterations only its early falls finish, and a mean over those
        alone (the logged reward, the summary's final_mean_reward) would read as a collapse.
        """
        return {"rewards": list(getattr(self.logger, "rewbuffer", [])),
                "lengths": list(getattr(self.logger, "lenbuffer", []))}

    @property
    def wall_s_total(self) -> float:
        return self.wall_s_before + time.time() - self._t0

    def speed(self, num_workers: int, decimation: int) -> dict:
        """This session's training speed, from rsl-rl's per-iteration collection and learning
        times (an iteration's save and logging are not in them).

        ``substeps_per_s``: robot physics substeps per second of collection,
        num_envs x num_steps_per_env x decimation / collection time.
        """
        times = getattr(self.logger, "times", [])
        collect = [c for c, _ in times]
        learn = [le for _, le in times]
        total = [c + le for c, le in times]

        def mean(xs):
            return round(statistics.fmean(xs), 4) if xs else None

        steps = self.env.num_envs * self.cfg["num_steps_per_env"] * decimation
        return {
            "s_per_it": mean(total),
            "s_per_it_last100": mean(total[-100:]),
            "collect_s_per_it": mean(collect),
            "learn_s_per_it": mean(learn),
            "substeps_per_s": round(steps * len(collect) / sum(collect), 1) if collect and sum(collect) > 0 else None,
            "num_workers": num_workers,
            "torch_threads": self._learn_threads,
            "loadavg_at_start": getattr(self, "loadavg_at_start", None),
            "iterations_timed": len(times),
        }

    def save(self, path: str, infos: dict | None = None) -> None:
        """rsl-rl's checkpoint, plus wall time and commits, written atomically.

        Written to ``<path>.tmp`` and renamed, so a save cut short (a signal, a full disk)
        leaves the previous checkpoints and no half file that resume=auto would pick up.
        The temp name does not match ``model_<it>.pt``. The logger (an upload, for wandb)
        sees only the final path.
        """
        self._write(path, self.alg.save(), self.current_learning_iteration, self._episode_stats(), infos)

    def save_last_done(self, run_dir: Path) -> Path | None:
        """On an interrupt: write the state after the last iteration this session finished as
        ``model_<it>.pt``; None when none finished (the checkpoint it resumed from is the latest)."""
        if self.last_done is None:
            return None
        it, state, episodes = self.last_done
        path = Path(run_dir) / f"model_{it}.pt"
        self._write(str(path), state, it, episodes)
        return path

    def _write(self, path: str, state: dict, it: int, episodes: dict, infos: dict | None = None) -> None:
        saved = dict(state)
        saved["iter"] = it
        saved["infos"] = {**(infos or {}), "wall_s_total": self.wall_s_total, "commits": self.commits,
                          "recipe": getattr(self, "recipe", None), "setup": getattr(self, "setup", None),
                          "episode_stats": episodes}
        tmp = f"{path}.tmp"
        try:
            torch.save(saved, tmp)
            os.replace(tmp, path)
        finally:
            with contextlib.suppress(FileNotFoundError):
                os.remove(tmp)
        self.logger.save_model(path, it)

    def load(self, path: str, *args, **kwargs) -> dict:
        infos = super().load(path, *args, **kwargs) or {}
        self.wall_s_before = float(infos.get("wall_s_total", 0.0))
        self.commits = list(infos.get("commits", [])) + self.commits
        episodes = infos.get("episode_stats") or {}  # absent in checkpoints written before it was kept
        self.logger.rewbuffer.extend(episodes.get("rewards", []))
        self.logger.lenbuffer.extend(episodes.get("lengths", []))
        self._t0 = time.time()
        return infos

    def learn_with_bar(self, total_iterations: int) -> None:
        """Train until ``total_iterations`` iterations are done, from wherever we are."""
        start = self.current_learning_iteration
        with progress_bar(total=total_iterations, initial=start, desc="train", unit="it") as bar:
            self.logger.bar = bar
            self.learn(total_iterations - start)
            self.logger.bar = None


def interrupt_once(signum, frame) -> None:
    """Handler for SIGINT and SIGTERM: raise KeyboardInterrupt once, then ignore both.

    ``timeout -s TERM`` signals the whole process group, and a user may press Ctrl-C twice;
    a second signal must not cut short the checkpoint save or the workers' shutdown.
    """
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    raise KeyboardInterrupt


CKPT = re.compile(r"model_(\d+)\.pt$")


def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """(iteration, path) of every model_<it>.pt in run_dir, oldest first."""
    out = []
    for p in Path(run_dir).glob("model_*.pt"):
        m = CKPT.search(p.name)
        if m:
            out.append((int(m.group(1)), p))
    return sorted(out)


def restart_csv(path: Path, header: list[str], keep) -> None:
    """Rewrite a per-step CSV with ``header`` and only the rows whose first column (an int)
    passes ``keep``: on resume, the rows of the interrupted, unsaved part go."""
    rows = []
    if path.exists():
        with path.open(newline="") as f:
            rows = [r for r in csv.reader(f)][1:]
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(r for r in rows if r and keep(int(r[0])))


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

    def __init__(self, path: Path, start: int = 0):
        self.path = Path(path)
        restart_csv(self.path, self.HEADER, lambda first: first < start)

    def write(self, it: int, a: dict, rewards, lengths) -> None:
        losses = a.get("loss_dict") or {}
        std = a.get("action_std")
        row = [it, statistics.mean(rewards) if len(rewards) else "", statistics.mean(lengths) if len(lengths) else "",
               float(std.detach().mean()) if std is not None else "", a.get("learning_rate", ""),
               *(losses.get(k, "") for k in self.LOSSES), a["collect_time"], a["learn_time"]]
        with self.path.open("a", newline="") as f:
            csv.writer(f).writerow([f"{v:.6g}" if isinstance(v, float) else v for v in row])


def training_csv_from_tensorboard(run_dir: Path) -> Path | None:
    """Write <run_dir>/training.csv from the run's TensorBoard events, for runs started
    before the trainer wrote it. Columns as TrainingCSV; None if there are no events."""
    events = sorted(Path(run_dir).glob("events.out.tfevents*"))
    if not events:
        return None
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = {"mean_reward": "Train/mean_reward", "mean_episode_length": "Train/mean_episode_length",
            "action_std": "Policy/mean_std", "learning_rate": "Loss/learning_rate",
            **{f"loss_{k}": f"Loss/{k}" for k in TrainingCSV.LOSSES},
            "collect_s": "Perf/collection_time", "learn_s": "Perf/learning_time"}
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
