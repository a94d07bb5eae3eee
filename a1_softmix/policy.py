"""Load a trained policy for deterministic evaluation: an ONNX file (policy.onnx, run by
onnxruntime), an exported TorchScript file (policy.pt) or an rsl-rl checkpoint
(model_<it>.pt), each read as data: nothing in a policy file runs.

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

from a1_softmix import checkpoints, heads, onnx_policy, script_weights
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
    (checkpoints.UnsafeCheckpointError) or its action size does not match the controller's.

    Nothing in the file runs: an ONNX graph goes to onnxruntime; a checkpoint's and a
    TorchScript archive's weights are read as data (checkpoints.load, script_weights) into
    the actor this config builds (``actor_cfg``: the run's train.actor through heads.actor_config)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"checkpoint={path}: no such file (give a model_<it>.pt, an exported policy.pt "
                          f"or a policy.onnx)")
    if path.suffix == ".onnx":
        return onnx_policy.load(path, obs_dim, num_actions)
    actor = read_actor(path, obs_dim, num_actions, actor_cfg)
    forward = tensor_policy(actor)

    def policy(obs: np.ndarray) -> np.ndarray:
        with torch.inference_mode():
            return forward(torch.from_numpy(np.ascontiguousarray(obs))).numpy()

    return policy


def read_actor(path: Path | str, obs_dim: int, num_actions: int, actor_cfg: dict) -> torch.nn.Module:
    """The actor that ``actor_cfg`` builds, holding the weights of a model_<it>.pt or an
    exported policy.pt at ``path`` (both read as data); ConfigError naming ``checkpoint``."""
    path = Path(path)
    script = is_torchscript(path)
    try:
        state = script_weights.state_dict(path) if script else checkpoints.load(path)["actor_state_dict"]
    except checkpoints.UnsafeCheckpointError as e:
        raise ConfigError(f"checkpoint={e}") from None
    except Exception as e:  # noqa: BLE001
        raise ConfigError(f"checkpoint={path}: not an ONNX, TorchScript policy or rsl-rl checkpoint "
                          f"({type(e).__name__})") from None
    return actor_from_state(state, obs_dim, num_actions, actor_cfg, exported=script, path=path)


def tensor_policy(actor: torch.nn.Module) -> Callable[[torch.Tensor], torch.Tensor]:
    """(n, obs_dim) -> (n, num_actions) through an rsl-rl actor: what its TorchScript export
    computes, to the bit (tests/test_onnx.py)."""
    def forward(x: torch.Tensor) -> torch.Tensor:
        return actor(TensorDict({"policy": x}, batch_size=[x.shape[0]]))

    return forward


def actor_from_state(state: dict, obs_dim: int, num_actions: int, actor_cfg: dict, exported: bool = False,
                     path: Path | str = "the policy") -> torch.nn.Module:
    """The rsl-rl actor (MLPModel, or heads.GroupHeadsModel) that ``actor_cfg`` builds, holding
    ``state`` (its state_dict; ``exported``: a TorchScript export's, which lacks the action
    distribution's parameters and nothing else), in eval mode: deterministic actions.
    ConfigError naming ``checkpoint`` when the weights do not fit this controller's network."""
    actor = build_actor(obs_dim, num_actions, actor_cfg)
    try:  # a size mismatch raises; a name mismatch is in the lists
        missing, unexpected = actor.load_state_dict(state, strict=not exported)
        fits = not unexpected and all(k.startswith("distribution") for k in missing)
    except RuntimeError:
        fits = False
    if not fits:
        raise ConfigError(f"checkpoint={path}: its network does not fit this controller ({num_actions} actions, "
                          f"actor {actor_cfg.get('hidden_dims')})")
    return actor.eval()


def build_actor(obs_dim: int, num_actions: int, actor_cfg: dict) -> torch.nn.Module:
    """A fresh rsl-rl actor (obs_dim -> num_actions) as the trainer builds it from ``actor_cfg``."""
    cfg = {k: v for k, v in actor_cfg.items() if k != "class_name"}
    probe = TensorDict({"policy": torch.zeros(1, obs_dim)}, batch_size=[1])
    return heads.model_class(actor_cfg)(probe, {"actor": ["policy"]}, "actor", num_actions, **cfg)
