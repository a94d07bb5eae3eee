"""rsl_rl.env.VecEnv over the robot pool: torch float32 TensorDicts, time-outs, logs."""

from __future__ import annotations

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from a1_softmix.envs.batch import BatchSpec
from a1_softmix.envs.pool import RobotPool
from a1_softmix.errors import NonFiniteError


def count_nonfinite_actions(actions: np.ndarray, counts: np.ndarray) -> int:
    """Add 1 to ``counts`` (n,) for each robot whose action row (n, A) holds a NaN or an
    infinity (the controller stack would run it as zeros); the number of such robots."""
    bad = ~np.isfinite(actions).all(axis=1)
    counts += bad
    return int(bad.sum())


class A1VecEnv(VecEnv):
    """All robots of a ``RobotPool`` as one vectorised env for rsl-rl.

    Observation groups: "policy" (the 84 Table I values), used by actor and critic.
    ``episode_length_buf`` is authoritative: it is copied to the workers before each
    step (rsl-rl may randomise it) and read back after.
    """

    def __init__(self, spec: BatchSpec, num_workers: int, cfg: dict | None = None, timeout_s: float = 120.0):
        self.pool = RobotPool(spec, num_workers, timeout_s)
        self.buf = self.pool.buffers
        self.num_envs = spec.num_total
        self.num_actions = self.buf["action"].shape[1]
        self.policy_dt = spec.sim.dt * spec.sim.decimation
        self.max_episode_length = int(round(spec.task.episode_s / self.policy_dt))
        self.device = "cpu"
        self.cfg = cfg or {}
        self.term_names = [n for n in (spec.task.rewards or {})]
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.step_count = 0
        self.on_step = None  # callback(env_step, mean_weights) after every step
        self.weight_names: list[str] = []
        self.nonfinite_actions = np.zeros(self.num_envs, dtype=np.int64)  # per robot, this session
        self.pool.reset()
        self._sync_from_pool()

    def _sync_from_pool(self) -> None:
        self.episode_length_buf.copy_(torch.from_numpy(self.buf["ep_len"].astype(np.int64)))

    def get_observations(self) -> TensorDict:
        obs = torch.tensor(self.buf["obs"])
        return TensorDict({"policy": obs}, batch_size=[self.num_envs])

    def step(self, actions: torch.Tensor):
        a = actions.detach().cpu().numpy()
        bad = count_nonfinite_actions(a, self.nonfinite_actions)
        if bad:  # a training on zeros where the policy said NaN would learn from a lie
            raise NonFiniteError(f"the policy emitted non-finite actions for {bad} of {self.num_envs} robots at env "
                                 f"step {self.step_count + 1}; training stopped (the last checkpoint is kept)")
        self.buf["action"][:] = a
        self.buf["ep_len"][:] = self.episode_length_buf.cpu().numpy()
        self.pool.step()
        self.step_count += 1
        self._sync_from_pool()
        b = self.buf
        weights = self.mean_weights()
        if self.on_step is not None:
            self.on_step(self.step_count, weights)
        rew = torch.tensor(b["reward"])
        terminated = torch.tensor(b["terminated"])
        time_outs = torch.tensor(b["timed_out"])
        dones = (terminated | time_outs).to(torch.long)
        extras = {"time_outs": time_outs, "log": self._episode_log(terminated | time_outs, weights)}
        return self.get_observations(), rew, dones, extras

    def _episode_log(self, done: torch.Tensor, weights: np.ndarray) -> dict:
        log = {}
        idx = done.nonzero(as_tuple=False).squeeze(-1).numpy()
        if len(idx):
            terms = self.buf["ep_terms"][idx]
            for j, name in enumerate(self.term_names):
                log[f"/reward/{name}"] = torch.tensor(terms[:, j])
            log["/episode/fall_rate"] = torch.tensor(self.buf["terminated"][idx].astype(np.float32))
        log["/episode/nonfinite_resets"] = float(self.buf["nonfinite"].sum())
        for name, w in zip(self.weight_names, weights):
            log[f"/weights/{name}"] = float(w)
        return log

    def mean_weights(self) -> np.ndarray:
        """(W,) mean over all robots of each mixing weight at this step."""
        return self.buf["weights"].mean(axis=0)

    def close(self) -> None:
        self.pool.close()
