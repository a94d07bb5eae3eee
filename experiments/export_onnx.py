"""policy.onnx beside every exported TorchScript policy.pt of a runs folder that has none:

    python -m experiments.export_onnx results/runs [--seeds 1]

For runs trained before every training exported ONNX (the committed ones have no
checkpoint, only policy.pt and config.yaml). The actor is rebuilt from the TorchScript file's
weights, read as data (policy.read_actor: the file's code never runs), exported with its layout
metadata, and checked by onnxruntime against that actor on 1024 observations drawn from the
policy's own normaliser statistics; a file that differs by more than onnx_policy.ATOL is removed and
the command exits non-zero.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import torch
from omegaconf import OmegaConf

from a1_softmix import heads, observations, onnx_policy
from a1_softmix.control.stack import stack_layout
from a1_softmix.errors import RunError
from a1_softmix.policy import read_actor, tensor_policy


def export_run(run: Path) -> float:
    """Write run/policy.onnx from run/policy.pt and run/config.yaml (or .hydra/config.yaml);
    the largest action difference to the policy.pt's actor."""
    cfg_path = next(p for p in (run / "config.yaml", run / ".hydra" / "config.yaml") if p.is_file())
    cfg = OmegaConf.load(cfg_path)
    layout = stack_layout(cfg.controller)
    actor = read_actor(run / "policy.pt", observations.OBS_DIM, layout.action_dim,
                       heads.actor_config(OmegaConf.to_container(cfg.train.actor, resolve=True), layout))
    out = run / "policy.onnx"
    onnx_policy.export(actor, out, onnx_policy.layout_metadata(observations.layout(), layout.parts))
    try:
        return onnx_policy.check(out, tensor_policy(actor), onnx_policy.sample_observations(actor))
    except onnx_policy.ExportError:
        out.unlink()
        raise


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path, help="a folder of <run>/seed<N>/policy.pt")
    ap.add_argument("--seeds", type=int, nargs="*", default=None, help="only these seeds (default: all)")
    args = ap.parse_args(argv)
    torch.set_num_threads(1)
    todo = [p.parent for p in sorted(args.runs.glob("*/seed*/policy.pt"))
            if args.seeds is None or int(p.parent.name.removeprefix("seed")) in args.seeds]
    for run in todo:
        onnx = run / "policy.onnx"
        if onnx.exists() and onnx.stat().st_mtime >= (run / "policy.pt").stat().st_mtime:
            continue
        try:
            err = export_run(run)
        except (RunError, StopIteration) as e:
            print(f"error: {run}: {e or 'no config.yaml beside policy.pt'}", file=sys.stderr)
            return 1
        print(f"{onnx}: matches policy.pt to {err:.1e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
