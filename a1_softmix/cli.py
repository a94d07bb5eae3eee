"""Shared entry-point plumbing: early checks of group names, one-line errors, run info."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

from hydra.errors import CompactHydraException

from a1_softmix.config import CONF_DIR, group_options
from a1_softmix.errors import ConfigError, RunError
from a1_softmix.overrides import override_dict, override_key

# Every config group: each folder of conf/ with YAML files in it (task, terrain, controller, ...).
CHECKED_GROUPS = tuple(sorted(d.name for d in CONF_DIR.iterdir() if d.is_dir() and any(d.glob("*.yaml"))))


def check_group_overrides(argv: list[str]) -> None:
    """Reject unknown config-group options (e.g. terrain=hilly) in one line, before Hydra.

    Handles +group=, ++group= and multirun comma lists (terrain=flat,uneven).
    """
    for arg in argv:
        if "=" not in arg or arg.startswith("hydra"):
            continue
        key, value = override_key(arg), arg.split("=", 1)[1]
        if key not in CHECKED_GROUPS:
            continue
        allowed = group_options(key)
        for v in value.split(","):
            v = v.strip()
            if v and v not in allowed:
                raise ConfigError(f"{key}={v}: unknown {key}; allowed: {', '.join(allowed)}")


def check_task_override(argv: list[str]) -> None:
    """The task group is not in the defaults list: require +task=... (or an experiment)."""
    if any(a.startswith("-") and a not in ("-m", "--multirun") for a in argv):
        return  # --help, --cfg job, ... : let Hydra answer
    if not override_dict(argv).keys() & {"task", "experiment"}:
        opts = " or ".join(f"+task={t}" for t in group_options("task"))
        raise ConfigError(f"task: no task given; add {opts}")


def die(msg: str, code: int = 2) -> None:
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(code)


def check_argv(argv: list[str]) -> None:
    """The checks of the command line that run before Hydra composes anything."""
    check_group_overrides(argv)
    check_task_override(argv)


# Sections whose keys are free-form in the schema; their owners check added keys
# (ControllerStack the members' Params, Task the rewards and commands, config.check_train
# the PPO and network arguments).
FREE_FORM = ("controller.members.", "task.rewards.", "task.commands.", "train.algorithm.", "train.actor.",
             "train.critic.")


def _flat_keys(node, prefix: str = "") -> list[str]:
    from omegaconf import DictConfig

    out = []
    for k in node.keys() if isinstance(node, DictConfig) else []:
        key = f"{prefix}{k}"
        out.append(key)
        v = node._get_node(k)
        if isinstance(v, DictConfig):
            out += _flat_keys(v, key + ".")
    return out


def _hydra_one_line(e: BaseException) -> str:
    lines = [ln.strip() for ln in str(e).splitlines() if ln.strip()]
    cause = e.__cause__ or e.__context__
    more = [ln.strip() for ln in str(cause).splitlines() if ln.strip()] if cause is not None else []
    key = next((ln.split(":", 1)[1].strip() for ln in lines + more if ln.startswith("full_key:")), None)
    first = lines[0] if lines else type(e).__name__
    if more and more[0] not in first:
        first += f" ({more[0]})"
    return f"{key}: {first}" if key and not first.startswith(key) else first


def compose_checked(config_name: str, argv: list[str]):
    """Compose the config the command asks for, as Hydra will, before Hydra writes anything:
    Hydra's own errors become one ConfigError line, and a key that ``+`` adds must exist in
    the schema (or in a FREE_FORM section), with the nearest valid key named."""
    import difflib

    from hydra import compose, initialize_config_dir

    overrides = [a for a in argv if "=" in a and not a.lstrip("+~").startswith("hydra")]
    added = [a.split("=", 1)[0][1:] for a in overrides
             if a.startswith("+") and not a.startswith("++") and a.split("=", 1)[0][1:] not in CHECKED_GROUPS]
    with initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3"):
        try:
            cfg = compose(config_name=config_name, overrides=overrides)
        except Exception as e:  # noqa: BLE001 - Hydra's and OmegaConf's errors, one line each
            msg = _hydra_one_line(e)
            if "not in struct" in msg:
                key = msg.split(":", 1)[0]
                msg += f"; a key the schema allows but this config does not set is added with +{key}=..."
            raise ConfigError(msg) from None
        if not added:
            return cfg
        base = compose(config_name=config_name, overrides=[a for a in overrides if a.split("=", 1)[0][1:] not in added])
    known = _flat_keys(base)
    for key in added:
        if key in known or key.startswith(FREE_FORM):
            continue
        near = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
        raise ConfigError(f"+{key}: no such key{f'; did you mean {near[0]}?' if near else ''} "
                          f"(every key: python -m a1_softmix.train +task=velocity --cfg job)")
    return cfg


def entry(main, config_name: str = "config"):
    """Wrap a Hydra main: check argv and compose it first (nothing is written before that);
    turn ConfigError into one line and exit 2. A multirun's launcher passes an interrupt on to
    its jobs and waits for them (interrupts.ForwardToChildren), then exits 130."""

    @functools.wraps(main)
    def wrapper():
        argv = sys.argv[1:]
        try:
            check_argv(argv)
            if not any(a.startswith("-") for a in argv):  # --help, --cfg, -m sweeps: Hydra's own
                compose_checked(config_name, argv)
        except ConfigError as e:
            die(str(e))
        if not any(a in ("-m", "--multirun") for a in argv):
            main()
            return
        from a1_softmix.interrupts import ForwardToChildren

        os.environ[LAUNCHER_PID] = str(os.getpid())  # its jobs tell by it whether they run beside it
        forward = ForwardToChildren().install()
        try:
            main()
        except (SystemExit, KeyboardInterrupt):  # a job's interrupt, after it was passed on
            if not forward.fired:
                raise
        if forward.fired:
            sys.exit(130)

    return wrapper


LAUNCHER_PID = "A1_SOFTMIX_LAUNCHER_PID"  # set by a multirun's launcher process (entry)


def in_parallel_job() -> bool:
    """Whether this process runs one job of a Hydra multirun beside others, in a process of its
    own (joblib's workers, submitit's jobs). Hydra's basic launcher runs its jobs one after the
    other in its own process: there a job's exit ends the sweep, as it should."""
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    multirun = HydraConfig.initialized() and HydraConfig.get().mode == RunMode.MULTIRUN
    return multirun and os.environ.get(LAUNCHER_PID) != str(os.getpid())


class JobFailed(CompactHydraException):
    """One multirun job's one-line error. Hydra's job runner records it (an Exception, not a
    sys.exit, which would make joblib kill the sibling jobs mid-save), the siblings finish,
    and Hydra prints the line and exits 1 once they have."""


def fail(msg: str, code: int) -> None:
    """End a task function with one line: exit ``code``, or in a multirun job raise JobFailed."""
    if in_parallel_job():
        print(f"error: {msg}", file=sys.stderr, flush=True)
        raise JobFailed(f"error: {msg}")
    die(msg, code)


def one_line_errors(fn):
    """Decorator for the body of a Hydra task function."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ConfigError as e:  # the command is not allowed: nothing ran
            fail(str(e), 2)
        except RunError as e:  # the run failed: the message says what was kept
            fail(str(e), 1)

    return wrapper


def strict_json(record: dict) -> dict:
    """``record`` with every NaN or infinite number (also in nested dicts) replaced by null, and
    ``null_reasons``: key -> why, so that strict JSON parsers read metrics.json."""
    import math

    reasons = {}

    def clean(obj, key):
        if isinstance(obj, float) and not math.isfinite(obj):
            reasons[key] = (f"not computable ({obj}): no valid step to average over"
                            if math.isnan(obj) else f"not finite ({obj})")
            return None
        if isinstance(obj, dict):
            return {k: clean(v, f"{key}.{k}" if key else k) for k, v in obj.items()}
        if isinstance(obj, (list, tuple)):
            return [clean(v, f"{key}[{i}]") for i, v in enumerate(obj)]
        return obj

    out = clean(dict(record), "")
    if reasons:
        out["null_reasons"] = {**out.get("null_reasons", {}), **reasons}
    return out


def git_commit() -> str:
    """The checkout's commit, with '-dirty' when tracked files have changed."""
    root = Path(__file__).resolve().parent.parent
    try:
        sha = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True, text=True,
                             check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "-uno"], cwd=root, capture_output=True,
                               text=True).stdout.strip()
        return sha + ("-dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


__all__ = ["CONF_DIR", "ConfigError", "check_group_overrides", "die", "entry", "git_commit", "one_line_errors"]


def write_result(res: dict, module: str, out: Path | None) -> dict:
    """Stamp ``res`` with the command that made it (``python -m module`` + this process's
    arguments, shell-quoted) and the commit; print it as JSON and also write it to ``out``."""
    import json
    import shlex

    res["command"] = f"python -m {module} " + shlex.join(sys.argv[1:])
    res["commit"] = git_commit()
    text = json.dumps(res, indent=2)
    print(text)
    if out:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(text + "\n")
    return res
