"""A run or evaluation directory is written only by the one process that may write it.

Hydra's own record (``.hydra/``) is switched off in conf/config.yaml
(``hydra.output_subdir: null``): Hydra writes it before the task function runs, so a
command that is then refused would already have rewritten a finished run's record.
``write_record`` writes the same three files once the command has been checked.
``lock`` holds an ``fcntl.flock`` on ``<dir>/.lock``: the kernel drops it when the
holder exits, even by SIGKILL, so a killed run never leaves its directory stuck.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
from pathlib import Path

from omegaconf import OmegaConf

from a1_softmix.errors import ConfigError
from a1_softmix.overrides import override_dict

LOCK_NAME = ".lock"


@contextlib.contextmanager
def lock(directory: Path):
    """Hold ``directory`` for this process; ConfigError naming the holder's pid if another holds it."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    fd = os.open(directory / LOCK_NAME, os.O_RDWR | os.O_CREAT, 0o644)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 32, 0).decode(errors="replace").strip() or "?"
            raise ConfigError(f"{directory}: in use by another process (pid {holder}); "
                              f"wait for it to end or stop it") from None
        os.ftruncate(fd, 0)
        os.pwrite(fd, f"{os.getpid()}\n".encode(), 0)
        yield
    finally:
        os.close(fd)  # releases the flock


def write_record(directory: Path, task_cfg, hydra_cfg=None, overrides: list[str] | None = None) -> None:
    """``.hydra/config.yaml`` (and hydra.yaml, overrides.yaml when given), as Hydra writes them."""
    out = Path(directory) / ".hydra"
    out.mkdir(parents=True, exist_ok=True)
    OmegaConf.save(task_cfg, out / "config.yaml")
    if hydra_cfg is not None:
        OmegaConf.save(OmegaConf.create({"hydra": hydra_cfg}), out / "hydra.yaml")
    if overrides is not None:
        OmegaConf.save(OmegaConf.create(list(overrides)), out / "overrides.yaml")


def record_from_hydra(directory: Path, cfg) -> None:
    """``write_record`` with the running Hydra job's config and overrides."""
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    write_record(directory, cfg, hc, list(hc.overrides.task))


def given_overrides() -> dict[str, str]:
    """key -> value of the running Hydra job's command-line overrides (+, ++ and ~ stripped)."""
    from hydra.core.hydra_config import HydraConfig

    return override_dict(HydraConfig.get().overrides.task)


# What a run's learning depends on: every key of these sections of its config, except those
# that only set how fast or how often it runs and logs (``NOT_LEARNING``), which a resume may change.
LEARNING_SECTIONS = ("seed", "task", "terrain", "controller", "actuator", "env", "train")
NOT_LEARNING = ("env.num_workers", "env.worker_timeout_s", "train.torch_threads", "train.max_iterations",
                "train.save_interval", "train.export", "train.weights_every_steps")


def _flat(node, prefix: str = "") -> dict:
    out = {}
    for k, v in node.items():
        key = f"{prefix}{k}"
        out.update(_flat(v, key + ".") if isinstance(v, dict) else {key: v})
    return out


def saved_config(run_dir: Path):
    """The training config a run directory records (``config.yaml`` once collected or put back
    from a stash, ``.hydra/config.yaml`` in runs/), or None for a bare policy file's folder."""
    for p in (Path(run_dir) / "config.yaml", Path(run_dir) / ".hydra" / "config.yaml"):
        if p.is_file():
            return OmegaConf.load(p)
    return None


def learning_change(saved, now) -> tuple[str, object, object] | None:
    """(key, saved value, value now) of the first learning key both configs have with different
    values, or None. Keys only one has (added to the code since, or dropped) are not compared."""
    def flat(cfg) -> dict:
        out = {}
        for sec in LEARNING_SECTIONS:  # section by section: an old config's run_name may not resolve now
            if sec not in cfg:
                continue
            node = OmegaConf.select(cfg, sec)
            out.update(_flat(OmegaConf.to_container(node, resolve=True), sec + ".")
                       if OmegaConf.is_config(node) else {sec: node})
        return {k: v for k, v in out.items() if not any(k == n or k.startswith(n + ".") for n in NOT_LEARNING)}

    was, is_ = flat(saved), flat(now)
    for key, value in is_.items():
        if key in was and was[key] != value:
            return key, was[key], value
    return None

