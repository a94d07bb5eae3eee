"""Load a trained policy for deterministic evaluation: an ONNX file (policy.onnx, run by
onnxruntime), an exported TorchScript file (policy.pt) or an rsl-rl checkpoint
(model_<it>.pt, read as data: checkpoints.load).

The format is read from the file itself, not guessed by trying loaders: ONNX by its
``.onnx`` name, TorchScript by the ``code/`` folder of its zip archive, anything else is a
checkpoint."""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Callable

import numpy as np
import torch
from tensordict import TensorDict

from a1_softmix import checkpoints, heads, onnx_policy
from a1_softmix.errors import ConfigError

Policy = Callable[[np.ndarray], np.ndarray]  # (n, obs_dim) float32 -> (n, num_actions)


def is_torchscript(path: Path) -> bool:
    """A TorchScript archive: a zip whose entries include <name>/code/ (torch.jit.save's layout)."""
    try:
        with zipfile.ZipFile(path) as z:
            return any("/code/" in n for n in z.namelist())
    except (zipfile.BadZipFile, OSError):
        return False


def load_policy(path: str | Path, obs_dim: int, num_actions: int, actor_cfg: dict) -> Policy:
    """Raises ConfigError naming ``checkpoint`` when the file is missing, unreadable, unsafe
    (checkpoints.UnsafeCheckpointError) or its action size does not match the controller's."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"checkpoint={path}: no such file (give a model_<it>.pt, an exported policy.pt "
                          f"or a policy.onnx)")
    if path.suffix == ".onnx":
        return onnx_policy.load(path, obs_dim, num_actions)
    if is_torchscript(path):
        try:
            forward = torch.jit.load(str(path), map_location="cpu").eval()
        except Exception as e:  # noqa: BLE001
            raise ConfigError(f"checkpoint={path}: a TorchScript archive that does not load ({type(e).__name__})") from None
    else:
        try:
            state = checkpoints.load(path)["actor_state_dict"]
        except checkpoints.UnsafeCheckpointError as e:
            raise ConfigError(f"checkpoint={e}") from None
        except Exception as e:  # noqa: BLE001
            raise ConfigError(f"checkpoint={path}: not an ONNX, TorchScript policy or rsl-rl checkpoint "
                              f"({type(e).__name__})") from None
        cfg = {k: v for k, v in actor_cfg.items() if k != "class_name"}
        probe = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
        actor = heads.model_class(actor_cfg)(probe, {"actor": ["policy"]}, "actor", num_actions, **cfg)
        try:
            actor.load_state_dict(state)
        except RuntimeError:
            raise ConfigError(f"checkpoint={path}: its network does not fit this controller "
                              f"({num_actions} actions)") from None
        actor.eval()

        def forward(x):
            return actor(TensorDict({"policy": x}, batch_size=[x.shape[0]]))

    with torch.inference_mode():
        out = forward(torch.zeros(1, obs_dim))
    if out.shape[-1] != num_actions:
        raise ConfigError(f"checkpoint={path}: outputs {out.shape[-1]} actions, controller needs {num_actions}")

    def policy(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return forward(torch.from_numpy(np.ascontiguousarray(obs))).numpy()

    return policy
