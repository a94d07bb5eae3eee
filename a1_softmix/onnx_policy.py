"""ONNX as a policy format: what robot stacks deploy (onnxruntime, no torch on the robot).

``export`` writes an rsl-rl actor (observation normaliser and MLP, deterministic output) to
one ``policy.onnx`` (weights inside, no external-data file), with a dynamic batch axis and
the observation and action layouts in its metadata; ``check`` runs it through onnxruntime
beside the actor on a batch of observations and refuses a file whose actions differ by more
than ``ATOL``; ``load`` gives an evaluator's policy function. The committed runs, which
have no checkpoint, are exported from their policy.pt's weights (policy.read_actor).

Metadata (``metadata_props``, each a JSON string): ``observation`` and ``action``: lists of
[name, size] in vector order; ``obs_dim`` and ``action_dim``: ints.
"""

from __future__ import annotations

import contextlib
import io
import json
import logging
import warnings
from pathlib import Path
from typing import Callable

import numpy as np
import torch

from a1_softmix.errors import ConfigError, RunError

ATOL = 1e-5  # |onnxruntime - actor| per action, on the check batch
INPUT, OUTPUT = "obs", "actions"  # rsl-rl's own ONNX names (_OnnxMLPModel)


class ExportError(RunError):
    """An ONNX export that does not compute what the actor computes; names the file."""


def layout_metadata(obs_layout: dict[str, slice], action_parts) -> dict[str, str]:
    """The metadata_props of a policy.onnx: obs_layout is name -> slice of the observation
    (observations.layout()), action_parts (name, width) pairs of the action vector
    (StackLayout.parts; zero widths dropped)."""
    obs = [[k, s.stop - s.start] for k, s in obs_layout.items()]
    act = [[k, int(w)] for k, w in action_parts if w]
    return {"observation": json.dumps(obs), "action": json.dumps(act),
            "obs_dim": json.dumps(sum(n for _, n in obs)), "action_dim": json.dumps(sum(n for _, n in act))}


def export(actor, path: Path | str, metadata: dict[str, str]) -> Path:
    """Write ``actor`` (rsl-rl MLPModel) to ``path``: input "obs" (batch, obs_dim) float32,
    output "actions" (batch, action_dim); ``metadata`` as the model's metadata_props."""
    import onnx

    path = Path(path)
    model = actor.as_onnx(verbose=False).to("cpu").eval()
    dummy = torch.zeros(2, model.input_size)
    with warnings.catch_warnings(), contextlib.redirect_stdout(io.StringIO()), _quiet_logging():
        warnings.simplefilter("ignore")  # torch.export's deprecation notes, once per export
        torch.onnx.export(model, (dummy,), str(path), input_names=[INPUT], output_names=[OUTPUT], dynamo=True,
                          dynamic_shapes=({0: torch.export.Dim("batch", min=1)},), opset_version=18,
                          external_data=False)
    proto = onnx.load(str(path))
    del proto.metadata_props[:]
    for k, v in metadata.items():
        proto.metadata_props.add(key=k, value=v)
    onnx.save(proto, str(path))
    return path


@contextlib.contextmanager
def _quiet_logging():
    """The exporter's and onnxscript's optimizer notes (a dozen log lines per export) off."""
    logging.disable(logging.WARNING)
    try:
        yield
    finally:
        logging.disable(logging.NOTSET)


def _session(path: Path):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = opts.inter_op_num_threads = 1  # a 38-wide MLP: threads only cost
    return ort.InferenceSession(str(path), opts, providers=["CPUExecutionProvider"])


def check(path: Path | str, reference: Callable[[torch.Tensor], torch.Tensor], obs: np.ndarray) -> float:
    """The largest |onnxruntime action - reference action| over ``obs`` (n, obs_dim); raises
    ExportError naming the file when it is over ATOL or not finite."""
    path = Path(path)
    obs = np.ascontiguousarray(obs, dtype=np.float32)
    got = _session(path).run([OUTPUT], {INPUT: obs})[0]
    with torch.inference_mode():
        want = reference(torch.from_numpy(obs)).numpy()
    err = float(np.abs(got - want).max()) if got.shape == want.shape else float("inf")
    if not np.isfinite(err) or err > ATOL:
        raise ExportError(f"{path}: onnxruntime's actions differ from the actor's by {err:.3g} "
                          f"(shapes {got.shape}, {want.shape}; allowed {ATOL:g}) on {len(obs)} observations")
    return err


def metadata(path: Path | str) -> dict:
    """The decoded metadata_props of a policy.onnx (empty for a file that has none)."""
    import onnx

    props = onnx.load(str(path), load_external_data=False).metadata_props
    return {p.key: json.loads(p.value) for p in props}


def load(path: Path | str, obs_dim: int, num_actions: int) -> Callable[[np.ndarray], np.ndarray]:
    """An evaluator's policy: (n, obs_dim) float32 -> (n, num_actions) through onnxruntime;
    ConfigError naming ``checkpoint`` when the file does not load or its sizes do not fit."""
    path = Path(path)
    try:
        sess = _session(path)
    except Exception as e:  # noqa: BLE001 - any unloadable file is the same error
        raise ConfigError(f"checkpoint={path}: not an ONNX model onnxruntime can run ({type(e).__name__})") from None
    (inp,), (out,) = sess.get_inputs(), sess.get_outputs()
    if inp.shape[-1] != obs_dim or out.shape[-1] != num_actions:
        raise ConfigError(f"checkpoint={path}: takes {inp.shape[-1]} observations and gives {out.shape[-1]} actions; "
                          f"this controller needs {obs_dim} and {num_actions}")

    def policy(obs: np.ndarray) -> np.ndarray:
        return sess.run([out.name], {inp.name: np.ascontiguousarray(obs, dtype=np.float32)})[0]

    return policy


def sample_observations(actor, n: int = 1024, seed: int = 0) -> np.ndarray:
    """(n, obs_dim) float32 observations drawn from the actor's own normaliser statistics
    (the mean and std of every observation it was trained on): a recorded-like batch for a
    policy whose rollouts are gone."""
    norm = actor.obs_normalizer
    mean, std = norm._mean.reshape(-1), norm._std.reshape(-1)
    g = torch.Generator().manual_seed(seed)
    return (mean + std * torch.randn(n, mean.numel(), generator=g)).numpy().astype(np.float32)
