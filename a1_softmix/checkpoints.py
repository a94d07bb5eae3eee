"""A run's model_<it>.pt checkpoints: found by iteration, written atomically, read back checked.

A checkpoint is rsl-rl's dict (``actor_state_dict``, ``critic_state_dict``,
``optimizer_state_dict``, ``iter``, ``infos``). ``write`` never leaves a half file under
a checkpoint's name and says "no space left on device" with the path when the disk is full;
``read`` refuses a file that does not load or holds a non-finite number, so that a damaged
checkpoint is found at resume and not later inside the PPO update; ``newest_readable`` is
the resume's fallback past damaged files.

A checkpoint is data: every read is ``torch.load(weights_only=True)`` (``load``), which builds
tensors, containers and numbers and nothing else, with SAFE_GLOBALS allowed beyond those. A file
that asks for any other type or function (a pickled object's ``__reduce__``, say) is refused as
UnsafeCheckpointError, naming the file and what it asked for; nothing in it runs.
"""

from __future__ import annotations

import contextlib
import errno
import os
import pickle
import re
from pathlib import Path

import torch

from a1_softmix.errors import RunError

CKPT = re.compile(r"model_(\d+)\.pt$")
STATE_KEYS = ("actor_state_dict", "critic_state_dict", "optimizer_state_dict")
# Globals a checkpoint of this project may need beyond weights_only's tensors, dicts, lists,
# strings and numbers. Listed from every .pt that torch.load reads in results/ and tests/
# (torch.serialization.get_unsafe_globals_in_checkpoint: none asks for one), and from the
# checkpoints a training writes now (tests/test_checkpoints.py keeps that so).
SAFE_GLOBALS: tuple = ()
_GLOBAL = re.compile(r"GLOBAL ([\w.]+)")


class CheckpointError(RunError):
    """A checkpoint that could not be written or read; the message names the file."""


class UnsafeCheckpointError(CheckpointError):
    """A file that asks the unpickler for a type or function outside weights_only's and SAFE_GLOBALS."""


def load(path: Path | str):
    """``torch.load(path, weights_only=True)`` on the CPU with SAFE_GLOBALS allowed;
    UnsafeCheckpointError naming the file and the global it asked for (nothing in it ran)."""
    path = Path(path)
    try:
        with torch.serialization.safe_globals(list(SAFE_GLOBALS)):
            return torch.load(path, weights_only=True, map_location="cpu")
    except pickle.UnpicklingError as e:
        m = _GLOBAL.search(str(e))
        if m is None:  # not a pickle at all, or a broken one: damaged, not unsafe
            raise CheckpointError(f"{path} is not a readable rsl-rl checkpoint (UnpicklingError)") from None
        asked = m.group(1)
        raise UnsafeCheckpointError(f"{path}: refused: it asks to load {asked}, which no checkpoint of this project "
                                    f"holds (read as data, weights_only=True; nothing in it ran)") from None


def checkpoints(run_dir: Path) -> list[tuple[int, Path]]:
    """(iteration, path) of every model_<it>.pt in run_dir, oldest first."""
    out = []
    for p in Path(run_dir).glob("model_*.pt"):
        m = CKPT.search(p.name)
        if m:
            out.append((int(m.group(1)), p))
    return sorted(out)


def write(path: Path | str, saved: dict) -> None:
    """torch.save ``saved`` to ``<path>.tmp`` and rename it to ``path``.

    A save cut short (a signal, a full disk) leaves the earlier checkpoints and no half file
    that resume=auto would pick up: the temp name does not match ``model_<it>.pt``. A full
    disk raises CheckpointError "no space left on device" naming the path and the newest
    checkpoint kept, instead of torch's "unexpected pos" chained tracebacks.
    """
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        torch.save(saved, tmp)
        os.replace(tmp, path)
    except (OSError, RuntimeError) as e:
        if not _disk_full(e):
            raise
        kept = [p for _, p in checkpoints(path.parent) if p != path]
        last = f"the last good checkpoint {kept[-1].name} is kept" if kept else "no earlier checkpoint exists"
        raise CheckpointError(f"no space left on device: could not write {path}; {last}") from None
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.remove(tmp)


def _disk_full(e: BaseException) -> bool:
    """ENOSPC, also when torch's zip writer wraps it in a RuntimeError ("unexpected pos")."""
    while e is not None:
        if isinstance(e, OSError) and e.errno in (errno.ENOSPC, errno.EDQUOT):
            return True
        if "No space left on device" in str(e):
            return True
        e = e.__cause__ or e.__context__
    return False


def read(path: Path | str) -> dict:
    """The checkpoint at ``path``; CheckpointError naming it when it does not load, lacks
    rsl-rl's keys, or holds a NaN or infinite number in any network or optimizer tensor."""
    path = Path(path)
    try:
        saved = load(path)
        int(saved["iter"])
        states = [saved[k] for k in STATE_KEYS]
    except UnsafeCheckpointError:
        raise
    except Exception as e:  # noqa: BLE001 - any unreadable file is the same error
        raise CheckpointError(f"{path} is not a readable rsl-rl checkpoint ({type(e).__name__})") from None
    for key, state in zip(STATE_KEYS, states):
        bad = _first_nonfinite(state)
        if bad is not None:
            raise CheckpointError(f"{path} holds non-finite numbers ({key} {bad})")
    return saved


def _first_nonfinite(obj, name: str = "") -> str | None:
    if isinstance(obj, torch.Tensor):
        return name or "tensor" if obj.is_floating_point() and not torch.isfinite(obj).all() else None
    if isinstance(obj, dict):
        for k, v in obj.items():
            found = _first_nonfinite(v, f"{name}.{k}" if name else str(k))
            if found is not None:
                return found
    if isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            found = _first_nonfinite(v, f"{name}[{i}]")
            if found is not None:
                return found
    return None


def newest_readable(run_dir: Path) -> tuple[Path | None, dict | None, list[str]]:
    """The newest model_<it>.pt in run_dir that ``read`` accepts, its contents, and one
    "<name> (<why>)" per newer checkpoint skipped on the way (newest first). A damaged file is
    skipped; an unsafe one (UnsafeCheckpointError) stops the search: someone put it there."""
    skipped = []
    for _, p in reversed(checkpoints(run_dir)):
        try:
            return p, read(p), skipped
        except UnsafeCheckpointError:
            raise
        except CheckpointError as e:
            skipped.append(f"{p.name} ({str(e).split(str(p), 1)[-1].strip()})")
    return None, None, skipped
