"""The weights of an exported TorchScript policy (policy.pt), read as data.

A TorchScript archive is a program: ``torch.jit.load`` compiles and runs the ``code/`` folder
it carries, so a crafted policy.pt runs whatever TorchScript can do. This project never loads
one that way. ``state_dict`` reads only the archive's ``data.pkl`` (the module tree's
attributes) and its ``data/<key>`` tensor records, with an unpickler that imports nothing:
every ``__torch__`` class becomes a plain record of its attributes, tensors are rebuilt from
their raw bytes here, and any other global is refused (checkpoints.UnsafeCheckpointError,
naming it). The caller puts the weights into an actor it builds from its own config
(policy.actor_from_state), so the network that runs is always the project's code.
"""

from __future__ import annotations

import collections
import pickle
import zipfile
from pathlib import Path

import torch

from a1_softmix.checkpoints import CheckpointError, UnsafeCheckpointError

# torch.<Name>Storage -> element dtype (torch/storage.py's typed storages)
_DTYPES = {"FloatStorage": torch.float32, "DoubleStorage": torch.float64, "HalfStorage": torch.float16,
           "BFloat16Storage": torch.bfloat16, "LongStorage": torch.int64, "IntStorage": torch.int32,
           "ShortStorage": torch.int16, "CharStorage": torch.int8, "ByteStorage": torch.uint8,
           "BoolStorage": torch.bool}


class _Record:
    """One TorchScript object (a module): its pickled attributes, nothing else."""

    def __setstate__(self, state):
        self.attrs = state if isinstance(state, dict) else {}


class _Storage:
    def __init__(self, dtype: torch.dtype):
        self.dtype = dtype


def _rebuild_tensor(storage: torch.Tensor, offset: int, size, stride, *_rest) -> torch.Tensor:
    """torch._utils._rebuild_tensor_v2's layout (storage, offset, size, stride, ...), as a copy."""
    return torch.as_strided(storage, tuple(size), tuple(stride), offset).clone()


class _Unpickler(pickle.Unpickler):
    def __init__(self, file, archive: zipfile.ZipFile, prefix: str, path: Path):
        super().__init__(file)
        self.archive, self.prefix, self.path = archive, prefix, path

    def find_class(self, module: str, name: str):
        if module == "__torch__" or module.startswith("__torch__."):
            return _Record
        if (module, name) == ("torch._utils", "_rebuild_tensor_v2"):
            return _rebuild_tensor
        if module == "torch" and name in _DTYPES:
            return _Storage(_DTYPES[name])
        if (module, name) == ("collections", "OrderedDict"):
            return collections.OrderedDict
        raise UnsafeCheckpointError(f"{self.path}: refused: it asks to load {module}.{name}, which no exported "
                                    f"policy holds (read as data; nothing in it ran)")

    def persistent_load(self, pid):
        kind, storage, key, _location, numel = pid
        if kind != "storage" or not isinstance(storage, _Storage):
            raise CheckpointError(f"{self.path}: a tensor record of an unknown kind ({kind})")
        raw = bytearray(self.archive.read(f"{self.prefix}/data/{key}"))
        flat = torch.frombuffer(raw, dtype=storage.dtype) if raw else torch.empty(0, dtype=storage.dtype)
        if flat.numel() != numel:
            raise CheckpointError(f"{self.path}: tensor record {key} holds {flat.numel()} numbers, not {numel}")
        return flat


def state_dict(path: Path | str) -> dict[str, torch.Tensor]:
    """The parameters and buffers of the TorchScript module at ``path``, by their dotted names
    (``mlp.0.weight``, ``obs_normalizer._mean``: torch.jit.load(path).state_dict()'s keys and
    values, without running the archive). CheckpointError naming the file when it is not a
    TorchScript archive; UnsafeCheckpointError when its data asks for anything but tensors."""
    path = Path(path)
    try:
        with zipfile.ZipFile(path) as archive:
            pkl = next((n for n in archive.namelist() if n.endswith("/data.pkl") and n.count("/") == 1), None)
            if pkl is None:
                raise CheckpointError(f"{path} is not a TorchScript archive (no data.pkl)")
            prefix = pkl.split("/")[0]
            if f"{prefix}/byteorder" in archive.namelist() and archive.read(f"{prefix}/byteorder").strip() != b"little":
                raise CheckpointError(f"{path}: a big-endian archive")  # frombuffer reads this machine's order
            with archive.open(pkl) as f:
                root = _Unpickler(f, archive, prefix, path).load()
    except (zipfile.BadZipFile, OSError, pickle.UnpicklingError, KeyError, ValueError, TypeError) as e:
        raise CheckpointError(f"{path} is not a readable TorchScript policy ({type(e).__name__})") from None
    if not isinstance(root, _Record):
        raise CheckpointError(f"{path} is not a TorchScript module")
    out: dict[str, torch.Tensor] = {}
    _flatten(root, "", out)
    return out


def _flatten(record: _Record, prefix: str, out: dict) -> None:
    for name, value in getattr(record, "attrs", {}).items():
        if isinstance(value, torch.Tensor):
            out[prefix + name] = value
        elif isinstance(value, _Record):
            _flatten(value, f"{prefix}{name}.", out)
