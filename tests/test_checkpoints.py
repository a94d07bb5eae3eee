"""Checkpoints survive being interrupted: atomic saves, and no signal during the interrupt save."""

from __future__ import annotations

import os
import signal
import time
from collections import deque

import pytest
import torch

from a1_softmix.checkpoints import checkpoints
from a1_softmix.interrupts import ignore_signal, interrupt_once
from a1_softmix.runner import Runner


class _Alg:
    def __init__(self):
        self.w = torch.arange(4.0)

    def save(self):  # live tensors, as rsl-rl's state_dict(), under rsl-rl's keys
        return {"actor_state_dict": {"w": self.w}, "critic_state_dict": {}, "optimizer_state_dict": {}}

    def load(self, loaded, load_cfg, strict):  # rsl-rl's PPO.load: True = take the iteration too
        self.w = loaded["actor_state_dict"]["w"]
        return True


class _Logger:
    def __init__(self):
        self.saved = []
        self.rewbuffer, self.lenbuffer = deque(maxlen=100), deque(maxlen=100)  # as rsl-rl's Logger

    def save_model(self, path, it):
        self.saved.append((path, it))


def _runner(it: int) -> Runner:
    """A Runner with just what save() touches (no env, no networks)."""
    r = Runner.__new__(Runner)
    r.alg, r.logger, r.current_learning_iteration = _Alg(), _Logger(), it
    r.wall_s_before, r._t0, r.commits = 12.5, time.time(), ["abc1234"]
    r.last_done = None
    return r


def test_a_save_round_trips_with_wall_time_and_commits(tmp_path):
    r = _runner(7)
    r.save(str(tmp_path / "model_7.pt"))
    assert r.logger.saved == [(str(tmp_path / "model_7.pt"), 7)]  # the final name, not the temp one
    saved = torch.load(tmp_path / "model_7.pt", weights_only=True)
    assert saved["iter"] == 7 and saved["infos"]["commits"] == ["abc1234"]
    assert 12.5 <= saved["infos"]["wall_s_total"] <= 12.5 + (time.time() - r._t0)  # earlier sessions + this one
    assert [p.name for p in tmp_path.iterdir()] == ["model_7.pt"]


def test_a_save_cut_short_leaves_the_old_checkpoints_and_no_half_file(tmp_path, monkeypatch):
    _runner(4).save(str(tmp_path / "model_4.pt"))
    before = (tmp_path / "model_4.pt").read_bytes()

    def half_write_then_signal(obj, f, *a, **k):
        with open(f, "wb") as fh:
            fh.write(b"PK\x03\x04 half a zip")
        raise KeyboardInterrupt  # what a second SIGTERM did mid-save

    monkeypatch.setattr(torch, "save", half_write_then_signal)
    with pytest.raises(KeyboardInterrupt):
        _runner(5).save(str(tmp_path / "model_5.pt"))
    assert [it for it, _ in checkpoints(tmp_path)] == [4]  # resume=auto picks model_4.pt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["model_4.pt"]
    assert (tmp_path / "model_4.pt").read_bytes() == before


def test_the_first_signal_interrupts_and_later_ones_are_ignored():
    """train.py's handler: `timeout -s TERM` hits the whole group, and people press Ctrl-C twice."""
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        signal.signal(signal.SIGINT, interrupt_once)
        signal.signal(signal.SIGTERM, interrupt_once)
        with pytest.raises(KeyboardInterrupt):
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(0.01)
        assert signal.getsignal(signal.SIGINT) is ignore_signal
        assert signal.getsignal(signal.SIGTERM) is ignore_signal
        os.kill(os.getpid(), signal.SIGTERM)  # while the checkpoint is written: nothing happens
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.01)
    finally:
        for s, handler in old.items():
            signal.signal(s, handler)


def test_an_interrupt_saves_the_last_finished_iteration_under_its_own_number(tmp_path):
    """Interrupted in iteration 8 (its update half done, the resumed counter already at 8):
    the file is model_7.pt with iteration 7's weights, so a resume redoes iteration 8."""
    r = _runner(6)
    r._keep_last_done(7)  # iteration 7 logged
    r.alg.w += 100.0  # iteration 8's update, in place, cut short
    r.current_learning_iteration = 8
    path = r.save_last_done(tmp_path)
    assert path == tmp_path / "model_7.pt"
    saved = torch.load(path, weights_only=True)
    assert saved["iter"] == 7
    assert saved["actor_state_dict"]["w"].tolist() == [0.0, 1.0, 2.0, 3.0]


def test_an_interrupt_before_any_iteration_finished_saves_nothing(tmp_path):
    assert _runner(5).save_last_done(tmp_path) is None
    assert list(tmp_path.iterdir()) == []


def test_a_resume_keeps_the_last_hundred_episodes_of_the_iteration_it_resumes(tmp_path):
    """A resume resets every robot, so its first finished episodes are early falls: the logged
    mean (and final_mean_reward) must still average the 100 episodes before the interrupt."""
    r = _runner(6)
    r.logger.rewbuffer.extend([50.0] * 99 + [48.0])
    r.logger.lenbuffer.extend([1000] * 100)
    r._keep_last_done(7)
    r.logger.rewbuffer.append(1.0)  # an episode of iteration 8, which is redone on resume
    path = r.save_last_done(tmp_path)

    resumed = _runner(0)
    resumed.load(str(path))
    assert list(resumed.logger.rewbuffer) == [50.0] * 99 + [48.0]
    assert list(resumed.logger.lenbuffer) == [1000] * 100
    resumed.logger.rewbuffer.append(2.0)  # the first early fall after the resume
    assert sum(resumed.logger.rewbuffer) / 100 == pytest.approx((98 * 50.0 + 48.0 + 2.0) / 100)


def test_a_checkpoint_without_episode_stats_still_resumes(tmp_path):
    r = _runner(3)
    r.save(str(tmp_path / "model_3.pt"))
    saved = torch.load(tmp_path / "model_3.pt", weights_only=True)
    del saved["infos"]["episode_stats"]  # as written before they were kept
    torch.save(saved, tmp_path / "model_3.pt")
    resumed = _runner(0)
    resumed.load(str(tmp_path / "model_3.pt"))
    assert len(resumed.logger.rewbuffer) == 0 and resumed.wall_s_before >= 12.5


class _Env:
    """What rsl-rl's learn touches before its first iteration: every robot just reset."""
    max_episode_length = 1000

    def __init__(self, n: int):
        self.num_envs, self.episode_length_buf = n, torch.zeros(n, dtype=torch.long)

    def get_observations(self):
        return torch.zeros(len(self.episode_length_buf), 3)


def _ready(r: Runner, n: int = 4096) -> Runner:
    r.env, r.device, r.is_distributed, r.cfg = _Env(n), "cpu", False, {"num_steps_per_env": 1}
    r.alg.train_mode = lambda: None
    r.logger.init_logging_writer, r.logger.writer = (lambda: None), None  # no files: nothing saved
    r.logger.process_env_step = lambda *a: None
    r.progress = type("P", (), {"bar": None})()
    return r


def test_a_resume_spreads_the_robots_episode_lengths_so_their_gaits_do_not_phase_lock():
    resumed = _ready(_runner(1374))
    resumed.learn_with_bar(1374)  # nothing left to run: only what happens before the first iteration
    lens = resumed.env.episode_length_buf
    assert 0 <= int(lens.min()) and int(lens.max()) < 1000
    assert len(torch.unique(lens)) > 900  # 4096 draws over 1000 values: nearly every value appears
    fresh = _ready(_runner(0))
    fresh.learn_with_bar(0)
    assert int(fresh.env.episode_length_buf.abs().sum()) == 0  # a first start keeps the recipe's start


def test_after_a_resume_each_robots_cut_first_episode_is_not_logged_and_its_next_one_is():
    """The random start cuts each robot's first episode after a resume short: its return would
    drag the logged mean reward down, so rsl-rl's Logger (the real one) never sees it."""
    from rsl_rl.utils.logger import Logger

    r = _runner(100)
    r.env = _Env(2)
    r.logger = Logger(None, {"algorithm": {}}, {}, 2, False, 1, 0, "cpu")
    r.logger.writer = object()  # logging on (rsl-rl skips everything without a writer)
    r.logger.rewbuffer.extend([50.0] * 3)  # the episodes before the interrupt, from the checkpoint
    r._skip_cut_episodes()
    one = torch.ones(2)

    def step(done0: int, done1: int):
        dones = torch.tensor([done0, done1])
        r.logger.process_env_step(one, dones, {"log": {"/reward/x": torch.arange(float(dones.sum())),
                                                       "/episode/nonfinite_resets": 0.0}})

    step(0, 0)
    step(1, 0)  # robot 0's cut first episode (2 steps): not logged, and no per-episode term either
    assert list(r.logger.rewbuffer) == [50.0] * 3
    assert "/reward/x" not in r.logger.ep_extras[-1] and r.logger.ep_extras[-1]["/episode/nonfinite_resets"] == 0.0
    step(1, 1)  # robot 0's first whole episode (1 step) is logged; robot 1's cut one (3 steps) is not
    assert list(r.logger.rewbuffer) == [50.0] * 3 + [1.0] and list(r.logger.lenbuffer) == [1.0]
    assert r.logger.ep_extras[-1]["/reward/x"].tolist() == [0.0]  # robot 0's term, robot 1's dropped
    step(1, 1)  # both whole now
    assert list(r.logger.rewbuffer)[-2:] == [1.0, 1.0]
