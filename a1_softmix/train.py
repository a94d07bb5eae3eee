"""Train a policy with rsl-rl's PPO: ``python -m a1_softmix.train +task=velocity terrain=uneven``.

The run directory is Hydra's (runs/<scale>/<task>_<terrain>_<controller>/seed<seed>):
it holds the resolved config, TensorBoard logs, model_<it>.pt checkpoints, weights.csv,
the exported policy and summary.json. Rerunning the same command resumes an
interrupted run (resume=auto) and skips a finished one.
"""

from __future__ import annotations

import json
import os
import signal
import time
from pathlib import Path

import hydra
import numpy as np
import torch
from hydra.core.hydra_config import HydraConfig
from omegaconf import OmegaConf

from a1_softmix import cli, heads, physics_setup, rundir
from a1_softmix.checkpoints import CheckpointError, checkpoints, newest_readable
from a1_softmix.checkpoints import read as read_checkpoint
from a1_softmix.config import ARCH_KEYS, arch_overrides, batch_spec, override_args, physics_of, register_configs, validate
from a1_softmix.control.stack import stack_layout
from a1_softmix.envs.pool import WorkerError
from a1_softmix.envs.vecenv import A1VecEnv
from a1_softmix.errors import ConfigError, RunError
from a1_softmix.physics_setup import training_setup
from a1_softmix.interrupts import interrupt_once
from a1_softmix.runner import Runner
from a1_softmix.training_log import TrainingCSV, WeightsCSV

register_configs()


def rsl_rl_config(cfg) -> dict:
    """The plain dict OnPolicyRunner wants (it mutates it: always a fresh copy)."""
    t = OmegaConf.to_container(cfg.train, resolve=True)
    return {
        "num_steps_per_env": t["num_steps_per_env"],
        "save_interval": t["save_interval"],
        "obs_groups": {"actor": ["policy"], "critic": ["policy"]},
        "algorithm": t["algorithm"],
        "actor": heads.actor_config(t["actor"], stack_layout(cfg.controller)),
        "critic": t["critic"],
        "recipe": t["recipe"],
        "setup": training_setup(cfg),  # Runner.save records it in the checkpoint's infos
        "logger": "tensorboard",
        "run_name": cfg.run_name,
    }


def check_setup(record: dict | None, now: dict, what, hint: str) -> None:
    """Raise a one-line ConfigError at the first key whose recorded value differs from now."""
    bad = physics_setup.mismatch(physics_setup.recorded(record), now)
    if bad is None:
        return
    key, was, value = bad
    if key == "arch":  # not one key: the network is chosen by config.ARCH_KEYS
        def net(a: str) -> str:
            return f"the network '{a.lstrip('_')}'" if a else "the paper's network"

        raise ConfigError(f"{', '.join(ARCH_KEYS)}: this command trains {net(value)}, {what} was trained with "
                          f"{net(was)}; {hint}")
    raise ConfigError(f"{key}={value}: {what} was trained with {key}={was}; {hint}")


def resolve_resume(cfg, run_dir: Path) -> tuple[Path | None, dict | None]:
    """The checkpoint to continue from and its contents, or (None, None) to start fresh;
    checked before any work. resume=auto and true take the newest checkpoint that reads
    (checkpoints.read) and say which newer ones they skipped; a named file must read."""
    r = cfg.resume
    if r in (False, "false", None):
        return None, None
    if r in (True, "true", "auto"):
        found = checkpoints(run_dir)
        if not found and (run_dir / "summary.json").exists():  # restored from results/: never overwrite it
            raise ConfigError(f"resume={r}: {run_dir} holds a finished run of fewer iterations than "
                              f"train.max_iterations and no model_<it>.pt to continue it from; move it away to train again")
        if not found:
            if r == "auto":
                return None, None
            raise ConfigError(f"resume=true: no model_<it>.pt to resume in {run_dir}")
        try:
            path, saved, skipped = newest_readable(run_dir)
        except CheckpointError as e:  # an unsafe file: refused, not skipped
            raise ConfigError(f"resume={r}: {e}") from None
        if path is None:
            raise ConfigError(f"resume={r}: no checkpoint in {run_dir} reads: {'; '.join(skipped)}; "
                              f"move them away or start over with resume=false")
        if skipped:
            print(f"resume: skipped {', '.join(skipped)}; resuming from {path.name}")
        return path, saved
    p = Path(str(r))
    if not p.is_file():
        raise ConfigError(f"resume={r}: no such checkpoint file; give true, false, auto or a model_<it>.pt path")
    try:
        return p, read_checkpoint(p)
    except CheckpointError as e:
        raise ConfigError(f"resume: {e}") from None


def checkpoint_to_resume(cfg, run_dir: Path) -> Path | None:
    """The checkpoint this run resumes from (None: from scratch), checked readable and trained
    with this run's recipe and physics; ConfigError otherwise."""
    ckpt, saved = resolve_resume(cfg, run_dir)
    if ckpt is not None:
        check_setup(saved.get("infos"), training_setup(cfg), ckpt,
                    "resume it with that, or start over with resume=false")
        # beyond the physics: any key the learning depends on (rewards, gains, PPO, terrain, ...)
        old = rundir.saved_config(run_dir) if ckpt.parent.resolve() == run_dir.resolve() else None
        bad = rundir.learning_change(old, cfg) if old is not None else None
        if bad is not None:
            key, was, now = bad
            raise ConfigError(f"{key}={now}: {run_dir} was trained with {key}={was} (its config.yaml); "
                              f"resume it with that, or start over with resume=false")
    return ckpt


def finished_record(run_dir: Path, max_iterations: int) -> dict | None:
    """The summary.json of a run that has trained max_iterations, else None. The summary is
    written only once the last iteration is saved, so it is the proof: a run restored from
    results/ (experiments.restore: policy and summary, no checkpoints) counts as finished."""
    path = run_dir / "summary.json"
    if not path.exists():
        return None
    done = json.loads(path.read_text())
    final = run_dir / f"model_{max_iterations - 1}.pt"
    return done if final.exists() or int(done.get("iterations") or 0) >= max_iterations else None


@hydra.main(config_path="../conf", config_name="config", version_base="1.3")
@cli.one_line_errors
def main(cfg) -> dict | None:
    validate(cfg)
    run_dir = Path(HydraConfig.get().runtime.output_dir)
    if not cfg.controller.trainable:
        print(f"controller={cfg.controller.name} is evaluated, not trained: "
              f"python -m a1_softmix.evaluate +task={cfg.task.name} terrain={cfg.terrain.name} "
              f"controller={cfg.controller.name}")
        return None
    done = finished_record(run_dir, cfg.train.max_iterations)
    if done is not None:
        check_setup(done, training_setup(cfg), run_dir, "move it away to train again")
        print(f"already trained: {run_dir} (delete it to train again)")
        return done
    ckpt = checkpoint_to_resume(cfg, run_dir)
    with rundir.lock(run_dir):  # checked: from here on this process writes the run directory
        rundir.record_from_hydra(run_dir, cfg)
        summary = train(cfg, run_dir, ckpt)
    (run_dir / "summary.json").write_text(json.dumps(summary, indent=2))
    print(f"done: {run_dir}  mean reward {summary['final_mean_reward']}")
    if summary["nonfinite_resets"]:
        print(f"warning: {summary['nonfinite_resets']} robot resets for a non-finite physics state this session "
              f"(summary.json nonfinite_resets): the physics blew up; the rewards of those episodes are not real")
    return summary


def train(cfg, run_dir: Path, ckpt: Path | None) -> dict:
    """Train (from ``ckpt`` or from scratch) to train.max_iterations; the summary.

    An interrupt saves the last finished iteration and exits 130 (in a multirun job: ends the
    job, and the launcher exits 130 once its other jobs have saved too); a dead or hung worker saves
    it too and ends in one RunError line; a policy that goes non-finite ends in one line with
    nothing saved after the last good checkpoint.
    """
    torch.set_num_threads(cfg.train.torch_threads)
    torch.manual_seed(cfg.seed)
    np.random.seed(cfg.seed)
    signal.signal(signal.SIGINT, interrupt_once)  # SIGTERM too: saves and exits like Ctrl-C
    signal.signal(signal.SIGTERM, interrupt_once)
    spec = batch_spec(cfg, cfg.env.num_envs, cfg.seed, "none")
    weight_names = list(stack_layout(spec.controller).weight_names)
    env = A1VecEnv(spec, cfg.env.num_workers, OmegaConf.to_container(cfg, resolve=True),
                   cfg.env.worker_timeout_s)
    env.weight_names = weight_names
    t0 = time.time()
    try:
        runner = Runner(env, rsl_rl_config(cfg), str(run_dir), "cpu")
        runner.commits = [cli.git_commit()]  # the code this session runs
        finished = False
        if ckpt is not None:
            runner.load(str(ckpt))
            finished = runner.current_learning_iteration >= cfg.train.max_iterations - 1
            if finished:  # the final checkpoint without its summary: export and summarise only
                print(f"{ckpt} is the last iteration: exporting it")
            else:
                runner.current_learning_iteration += 1  # model_<it>.pt holds iteration it's update
                print(f"resumed from {ckpt} at iteration {runner.current_learning_iteration}")
        if not finished:
            runner.session_starts.append(runner.current_learning_iteration)
        env.step_count = runner.current_learning_iteration * cfg.train.num_steps_per_env
        try:
            if not finished:  # the writers drop the rows past the checkpoint; a finished run keeps all
                runner.progress.csv = TrainingCSV(run_dir / "training.csv", runner.current_learning_iteration)
                env.on_step = WeightsCSV(run_dir / "weights.csv", weight_names, cfg.train.weights_every_steps,
                                         env.step_count)
                runner.learn_with_bar(cfg.train.max_iterations)
        except KeyboardInterrupt:
            path = runner.save_last_done(run_dir)  # further signals are ignored from here on (interrupt_once)
            runner.close_log()
            if path is None:
                msg = (f"interrupted before an iteration finished: nothing new to save; "
                       f"rerun the same command to resume{f' from {ckpt}' if ckpt else ''}")
            else:
                msg = f"interrupted: saved {path}; rerun the same command to resume"
            print("\n" + msg, flush=True)
            if cli.in_parallel_job():  # the sibling jobs save too; the launcher exits 130
                raise cli.JobFailed(msg) from None
            raise SystemExit(130)
        except WorkerError as e:
            path = runner.save_last_done(run_dir)
            runner.close_log()
            kept = f"saved {path.name} (the last finished iteration)" if path else "no iteration finished this session"
            raise RunError(f"{e}; {kept}; rerun the same command to resume") from None
        except RunError:  # a full disk, a policy gone non-finite: nothing more can be saved
            runner.close_log()
            raise
        wall = time.time() - t0
        if "jit" in cfg.train.export:
            runner.export_policy_to_jit(str(run_dir), "policy.pt")
        if "onnx" in cfg.train.export:
            export_onnx(runner, run_dir / "policy.onnx", spec)
        summary = summarize(cfg, run_dir, runner, wall)
    finally:
        env.close()
    return summary


def export_onnx(runner, path: Path, spec) -> Path:
    """policy.onnx of the trained actor, with its observation and action layout, checked by
    onnxruntime against the actor on the last rollout's observations (or, for a run whose
    last iteration was trained in an earlier session, the env's first ones); ExportError
    (the training exits non-zero) when they differ by more than onnx_policy.ATOL."""
    from tensordict import TensorDict

    from a1_softmix import observations, onnx_policy

    actor = runner.alg.get_policy().eval()
    storage = getattr(runner.alg, "storage", None)
    recorded = storage.observations["policy"].reshape(-1, observations.OBS_DIM) if storage is not None else None
    if recorded is None or not recorded.abs().sum():
        recorded = runner.env.get_observations()["policy"]
    idx = torch.randperm(len(recorded), generator=torch.Generator().manual_seed(0))[:1024]
    obs = recorded[idx].numpy()
    meta = onnx_policy.layout_metadata(observations.layout(), stack_layout(spec.controller).parts)
    onnx_policy.export(actor, path, meta)
    err = onnx_policy.check(path, lambda x: actor(TensorDict({"policy": x}, batch_size=[x.shape[0]])), obs)
    print(f"exported {path}: onnxruntime matches the actor to {err:.1e} on {len(obs)} recorded observations")
    return path


def action_std(actor_state: dict) -> float | None:
    """Mean exploration std of the actor's Gaussian over action dims (scalar or log std)."""
    for k, v in actor_state.items():
        if k.endswith("log_std_param"):
            return round(float(v.exp().mean()), 4)
        if k.endswith("std_param"):
            return round(float(v.mean()), 4)
    return None


def summarize(cfg, run_dir: Path, runner, wall_s: float) -> dict:
    import statistics

    rew = list(runner.logger.rewbuffer)
    if not rew and (run_dir / "training.csv").exists():  # exported without training this session
        import pandas as pd

        last = pd.read_csv(run_dir / "training.csv").tail(1)
        rew = [float(last.mean_reward.iloc[0])] if len(last) and pd.notna(last.mean_reward.iloc[0]) else []
    weights = {}
    wcsv = run_dir / "weights.csv"
    if wcsv.exists():
        import pandas as pd

        df = pd.read_csv(wcsv)
        if len(df):
            tail = df.tail(max(1, len(df) // 10))
            weights = {c: round(float(tail[c].mean()), 4) for c in df.columns if c != "env_step"}
    return {
        "command": f"python -m a1_softmix.train +task={cfg.task.name} terrain={cfg.terrain.name} "
                   f"controller={cfg.controller.name} scale={cfg.scale} seed={cfg.seed}"
                   + override_args(physics_of(cfg))
                   + "".join(f" {o}" for o in arch_overrides(HydraConfig.get().overrides.task)),
        "physics_overrides": physics_of(cfg),  # how its physics differs from the tables' (config.TABLES_PHYSICS)
        "scale": cfg.scale,
        "seed": cfg.seed,
        "recipe": cfg.train.recipe,
        "actuator": OmegaConf.to_container(cfg.actuator, resolve=True),
        "setup": training_setup(cfg),
        "commit": runner.commits[-1],  # the code of the session that finished the run
        "commits_all_sessions": runner.commits,
        "session_start_iterations": runner.session_starts,  # those recorded (since 2026-12-25)
        "num_envs": cfg.env.num_envs,
        "iterations": runner.current_learning_iteration + 1,
        "wall_s_this_session": round(wall_s, 1),
        "wall_s_total": round(runner.wall_s_total, 1),  # all sessions of this run (resumes included)
        "final_mean_reward": round(statistics.mean(rew), 3) if rew else None,
        "final_mean_weights": weights,
        "final_action_std": action_std(runner.alg.save()["actor_state_dict"]),
        "cpu_count": os.cpu_count(),
        # this session's robot resets for a non-finite physics state, and robot-steps whose
        # policy action was not finite (a training stops at the first)
        "nonfinite_resets": int(runner.env.buf["nonfinite"].sum()),
        "nonfinite_actions": int(runner.env.nonfinite_actions.sum()),
        "speed": runner.speed(cfg.env.num_workers, cfg.env.sim.decimation),  # this session's
    }


if __name__ == "__main__":
    cli.entry(main)()
