"""rsl-rl's OnPolicyRunner with a progress bar instead of its per-iteration text block,
checkpoints that carry the run's history, and a snapshot of the last finished iteration
for an interrupt.

Built from rsl-rl 5.5.1's own extension points: the log writer (``cfg["logger"]``, see
training_log.IterationLog), the algorithm class (``algorithm.class_name``: ppo.BoundedPPO,
which runs its update on ``update_threads``) and the runner's ``save``/``load``.
"""

from __future__ import annotations

import contextlib
import copy
import os
import time
from pathlib import Path

import torch
from rsl_rl.runners import OnPolicyRunner

from a1_softmix import checkpoints
from a1_softmix.errors import NonFiniteError
from a1_softmix.training_log import Progress, progress_bar

LOG_WRITER = "a1_softmix.training_log:IterationLog"


class Runner(OnPolicyRunner):
    """Adds a progress bar and keeps the training wall time across resumes (in the
    checkpoint's ``infos``)."""

    def __init__(self, env, train_cfg: dict, log_dir: str | None, device: str = "cpu"):
        self.progress = Progress()
        train_cfg = {**train_cfg, "logger": {"class_name": LOG_WRITER, "progress": self.progress}}
        super().__init__(env, train_cfg, log_dir, device)
        self.progress.episodes = self.logger
        self.progress.after_iteration = self._keep_last_done
        self.loadavg_at_start, self.wall_s_before = [round(x, 2) for x in os.getloadavg()], 0.0  # 1, 5, 15 min
        self.commits: list[str] = []  # the code commit of every session of this run, oldest first
        # the first iteration of every session (each restarts the robots' random streams from the
        # seed, so a run is replayed only from where its sessions began); kept since 2026-12-25
        self.session_starts: list[int] = []
        self.recipe: str | None = train_cfg.get("recipe")  # conf/train/<recipe>.yaml, kept in infos
        self.setup: dict | None = train_cfg.get("setup")  # recipe and physics (physics_setup.training_setup)
        self._t0 = time.time()
        # Rollouts run a tiny MLP: one thread, so no idle OpenMP thread spins on a core
        # the physics workers need. BoundedPPO's update takes them all back.
        self._learn_threads = torch.get_num_threads()
        self.alg.update_threads = self._learn_threads
        torch.set_num_threads(1)
        # The state after the last iteration this session finished, for an interrupt: the live
        # networks may be halfway through the next update, and current_learning_iteration names
        # the resumed iteration before that iteration has run.
        self.last_done: tuple[int, dict, dict] | None = None

    def _keep_last_done(self, it: int) -> None:
        """After iteration ``it``'s update: keep its state (~2 MB, about 1 ms); a non-finite
        parameter ends the training here, in one line, before it is saved or sampled from."""
        state = self.alg.save()
        for key in ("actor_state_dict", "critic_state_dict"):
            bad = [k for k, v in state.get(key, {}).items() if v.is_floating_point() and not torch.isfinite(v).all()]
            if bad:
                raise NonFiniteError(f"iteration {it}'s update left non-finite numbers in {key}.{bad[0]}; "
                                     f"training stopped, the checkpoints before it are kept")
        self.last_done = (it, copy.deepcopy(state), self._episode_stats())

    def _episode_stats(self) -> dict:
        """The logger's last 100 finished episodes (return, length in policy steps).

        Kept in the checkpoint because a resumed run resets every robot: for the first
        episode length of iterations only its early falls finish, and a mean over those
        alone (the logged reward, the summary's final_mean_reward) would read as a collapse.
        """
        return {"rewards": list(getattr(self.logger, "rewbuffer", [])),
                "lengths": list(getattr(self.logger, "lenbuffer", []))}

    @property
    def wall_s_total(self) -> float:  # this session's and every earlier one's
        return self.wall_s_before + time.time() - self._t0

    def speed(self, num_workers: int, decimation: int) -> dict:
        """This session's training speed (training_log.Progress.speed)."""
        substeps = self.env.num_envs * self.cfg["num_steps_per_env"] * decimation
        return {**self.progress.speed(substeps), "num_workers": num_workers, "torch_threads": self._learn_threads,
                "loadavg_at_start": self.loadavg_at_start}

    def save(self, path: str, infos: dict | None = None) -> None:
        """rsl-rl's checkpoint plus wall time, commits, recipe and setup, written atomically
        (checkpoints.write). The logger (an upload, for wandb) sees only the final path."""
        self._write(path, self.alg.save(), self.current_learning_iteration, self._episode_stats(), infos)

    def save_last_done(self, run_dir: Path) -> Path | None:
        """On an interrupt or a failure: write the state after the last iteration this session
        finished as ``model_<it>.pt``; None when none finished (the checkpoint it resumed from
        is the latest)."""
        if self.last_done is None:
            return None
        it, state, episodes = self.last_done
        path = Path(run_dir) / f"model_{it}.pt"
        if not path.exists():  # the regular save of that iteration may have written it already
            self._write(str(path), state, it, episodes)
        return path

    def _write(self, path: str, state: dict, it: int, episodes: dict, infos: dict | None = None) -> None:
        saved = dict(state)
        saved["iter"] = it
        saved["infos"] = {**(infos or {}), "wall_s_total": self.wall_s_total, "commits": self.commits,
                          "session_starts": getattr(self, "session_starts", []),
                          "recipe": getattr(self, "recipe", None), "setup": getattr(self, "setup", None),
                          "episode_stats": episodes}
        checkpoints.write(path, saved)
        self.logger.save_model(path, it)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True, map_location=None) -> dict:
        """rsl-rl's OnPolicyRunner.load, on the file as checkpoints.read accepts it: rsl-rl
        5.5.1's own load unpickles the whole file (it can run code), so it never sees the path."""
        loaded = checkpoints.read(path)
        if self.alg.load(loaded, load_cfg, strict):
            self.current_learning_iteration = loaded["iter"]
        infos = loaded.get("infos") or {}
        self.wall_s_before = float(infos.get("wall_s_total", 0.0))
        self.commits = list(infos.get("commits", [])) + self.commits
        self.session_starts = [int(i) for i in infos.get("session_starts", [])] + getattr(self, "session_starts", [])
        episodes = infos.get("episode_stats") or {}  # absent in checkpoints written before it was kept
        self.logger.rewbuffer.extend(episodes.get("rewards", []))
        self.logger.lenbuffer.extend(episodes.get("lengths", []))
        self._t0 = time.time()
        return infos

    def learn_with_bar(self, total_iterations: int) -> None:
        """Train until ``total_iterations`` iterations are done, from wherever we are.

        rsl-rl's Logger prints a text block per iteration to stdout; the bar (stderr) replaces it.
        """
        start = self.current_learning_iteration
        with progress_bar(total=total_iterations, initial=start, desc="train", unit="it") as bar, \
                open(os.devnull, "w") as quiet, contextlib.redirect_stdout(quiet):
            self.progress.bar = bar
            try:
                # A resume resets every robot at once; with a policy that no longer falls they would
                # time out together from then on, gaits phase-locked (weights.csv's mean w_tau then
                # swings by 0.1 step to step, against 0.007 before). Random episode lengths (legged_gym's
                # init_at_random_ep_len) spread them out again within one episode.
                if start > 0:
                    self._skip_cut_episodes()
                self.learn(total_iterations - start, init_at_random_ep_len=start > 0)
            finally:
                self.progress.bar = None

    def _skip_cut_episodes(self) -> None:
        """Leave each robot's first episode after a resume out of the logged returns and lengths:
        the random start cut it short, so it would drag the mean reward (and a run's
        final_mean_reward) down for an episode's worth of iterations. Training still learns
        from its steps (a time-out, bootstrapped)."""
        log, orig = self.logger, self.logger.process_env_step
        cut = torch.ones(self.env.num_envs, dtype=torch.bool)  # robots still in their first episode

        def process_env_step(rewards, dones, extras, intrinsic_rewards=None):
            done = dones.reshape(-1) > 0
            first = cut & done
            if first.any():
                extras = {**extras, "log": _whole_episodes_only(extras.get("log", {}), ~first[done])}
            orig(rewards, (done & ~first).to(dones.dtype).reshape(dones.shape), extras, intrinsic_rewards)
            if first.any():  # what rsl-rl does for a done episode, without logging it
                for buf in ("cur_reward_sum", "cur_episode_length", "cur_ereward_sum", "cur_ireward_sum"):
                    if hasattr(log, buf):
                        getattr(log, buf)[first] = 0
                cut[first] = False

        log.process_env_step = process_env_step

    def close_log(self) -> None:
        """Flush the TensorBoard events (rsl-rl stops its writer only after the last iteration)."""
        if self.logger.writer is not None:
            self.logger.stop_logging_writer()


def _whole_episodes_only(log: dict, whole: torch.Tensor) -> dict:
    """The env's step log (A1VecEnv._episode_log) with its per-episode values (tensors of one
    value per robot done this step) kept only where ``whole`` (bool, one per done robot); a key
    left with no episode is dropped, as the env does on a step where no episode ended."""
    out = {}
    for k, v in log.items():
        if torch.is_tensor(v) and v.shape[:1] == whole.shape:
            if whole.any():
                out[k] = v[whole]
        else:
            out[k] = v
    return out
