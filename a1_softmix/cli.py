"""Shared entry-point plumbing: early checks of group names, one-line errors, run info."""

from __future__ import annotations

import functools
import subprocess
import sys
from pathlib import Path

from a1_softmix.config import CONF_DIR, group_options
from a1_softmix.errors import ConfigError

CHECKED_GROUPS = ("task", "terrain", "controller", "actuator", "scale", "env", "train", "eval", "experiment")


def check_group_overrides(argv: list[str]) -> None:
    """Reject unknown config-group options (e.g. terrain=hilly) in one line, before Hydra.

    Handles +group=, ++group= and multirun comma lists (terrain=flat,uneven).
    """
    for arg in argv:
        if "=" not in arg or arg.startswith("hydra"):
            continue
        key, value = arg.split("=", 1)
        key = key.lstrip("+~")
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
    keys = {a.split("=", 1)[0].lstrip("+~") for a in argv if "=" in a}
    if not keys & {"task", "experiment"}:
        opts = " or ".join(f"+task={t}" for t in group_options("task"))
        raise ConfigError(f"task: no task given; add {opts}")


def die(msg: str, code: int = 2) -> None:
    print(f"error: {msg}", file=sys.stderr)
    sys.exit(code)


def check_argv(argv: list[str]) -> None:
    """The checks of the command line that run before Hydra composes anything."""
    check_group_overrides(argv)
    check_task_override(argv)


def entry(main):
    """Wrap a Hydra main: check argv first; turn ConfigError into one line and exit 2."""

    @functools.wraps(main)
    def wrapper():
        try:
            check_argv(sys.argv[1:])
        except ConfigError as e:
            die(str(e))
        main()

    return wrapper


def one_line_errors(fn):
    """Decorator for the body of a Hydra task function."""

    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        try:
            return fn(*args, **kwargs)
        except ConfigError as e:
            die(str(e))

    return wrapper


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


def write_with_setup(path: Path, out: dict, module: str, argv: list[str] | None, **setup) -> None:
    """Write ``out`` as JSON to ``path`` with a "setup" record: the command that made it
    (``python -m <module> <argv>``), the commit, the date and ``setup``'s extra keys."""
    import json
    import time

    argv = argv if argv is not None else sys.argv[1:]
    record = {"command": " ".join(["python -m", module, *argv]), "commit": git_commit(), **setup,
              "date": time.strftime("%Y-%m-%d %H:%M")}
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({**out, "setup": record}, indent=1) + "\n")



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
