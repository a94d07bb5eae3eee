"""A policy whose trunk feeds one head per controller group (the paper's second limitation:
"different controllers ... should require different depth of network").

``GroupHeadsModel`` is rsl-rl's MLPModel with its ``mlp`` replaced by ``GroupHeads``: a shared
trunk, then one head MLP per controller group (``position``, ``torque``: stack.py's groups),
each of its own depth, whose outputs are put back in the action layout's order
(StackLayout.parts). Everything else is rsl-rl's: the normaliser, the Gaussian, the TorchScript
and ONNX exports (they copy ``mlp``).

Config (``train.actor``)::

    class_name: a1_softmix.heads:GroupHeadsModel
    trunk_dims: [256, 128]
    head_dims: {position: [64], torque: [64, 64]}   # the torque head one layer deeper
    # groups (action indices per group) is filled in by the trainer from the controller
"""

from __future__ import annotations

import torch
from rsl_rl.models import MLPModel
from rsl_rl.modules import MLP
from rsl_rl.utils import resolve_nn_activation
from torch import nn

from a1_softmix.errors import ConfigError

CLASS_NAME = "a1_softmix.heads:GroupHeadsModel"


def action_groups(layout) -> dict[str, list[int]]:
    """kind -> indices of the action vector it owns: each member's actions by its kind, each
    group's weight logits (``logits/<first member>``) with that member's kind (StackLayout)."""
    from a1_softmix.control.base import registered

    reg = registered()
    out: dict[str, list[int]] = {}
    start = 0
    for name, width in layout.parts:
        if not width:  # a group of one member (PD alone) has no logits
            continue
        member = name.split("/", 1)[1] if name.startswith("logits/") else name
        out.setdefault(reg[member].kind, []).extend(range(start, start + width))
        start += width
    return {k: v for k, v in out.items() if v}


def actor_config(actor_cfg: dict, layout) -> dict:
    """The actor config rsl-rl builds from: a GroupHeadsModel's gets its ``groups`` from the
    controller's layout (StackLayout), any other is returned as it is."""
    if actor_cfg.get("class_name") != CLASS_NAME:
        return actor_cfg
    return {**actor_cfg, "groups": action_groups(layout)}


def model_class(actor_cfg: dict) -> type:
    """The rsl-rl model class an actor config builds: GroupHeadsModel or rsl-rl's MLPModel."""
    return GroupHeadsModel if actor_cfg.get("class_name") == CLASS_NAME else MLPModel


class GroupHeads(nn.Module):
    """(n, in_dim) -> trunk -> one head per group -> (n, out_dim) in the action layout's order."""

    def __init__(self, in_dim: int, trunk_dims: list[int], heads: list[tuple[list[int], list[int]]],
                 activation: str = "elu"):
        super().__init__()
        layers, d = [], in_dim
        for h in trunk_dims:
            layers += [nn.Linear(d, h), resolve_nn_activation(activation)]
            d = h
        self.trunk = nn.Sequential(*layers)
        # a head with no hidden layer is one linear map (rsl-rl's MLP needs a hidden layer)
        self.heads = nn.ModuleList([MLP(d, len(idx), dims, activation) if dims else nn.Linear(d, len(idx))
                                    for dims, idx in heads])
        order = torch.tensor([i for _, idx in heads for i in idx])
        self.register_buffer("inverse", torch.argsort(order))  # head outputs -> layout positions

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = self.trunk(x)
        return torch.cat([h(z) for h in self.heads], dim=-1).index_select(-1, self.inverse)


class GroupHeadsModel(MLPModel):
    """MLPModel with a trunk and a head per controller group (``groups``: kind -> action
    indices, from ``action_groups``; ``head_dims``: kind -> hidden sizes of its head)."""

    def __init__(self, obs, obs_groups, obs_set, output_dim, trunk_dims=(256, 128), head_dims=None, groups=None,
                 activation: str = "elu", obs_normalization: bool = False, distribution_cfg: dict | None = None,
                 hidden_dims=None):  # hidden_dims: the shared MLP's, unused (the recipe's actor has one)
        super().__init__(obs, obs_groups, obs_set, output_dim, [1], activation, obs_normalization, distribution_cfg)
        if not groups:
            raise ConfigError("train.actor.groups: GroupHeadsModel needs the controller's action groups "
                              "(the trainer fills them in from the controller)")
        head_dims = dict(head_dims or {})
        missing = sorted(set(groups) - set(head_dims))
        if missing:
            raise ConfigError(f"train.actor.head_dims: no head for {missing[0]}; give one per group "
                              f"({', '.join(sorted(groups))})")
        covered = sorted(i for idx in groups.values() for i in idx)
        width = self.distribution.input_dim if self.distribution is not None else output_dim
        if covered != list(range(width)):
            raise ConfigError(f"train.actor.groups cover {len(covered)} outputs; the policy has {width} "
                              "(a state-dependent std is not split by group)")
        self.mlp = GroupHeads(self._get_latent_dim(), list(trunk_dims),
                              [(list(head_dims[k]), list(groups[k])) for k in sorted(groups)], activation)
        if self.distribution is not None:
            self.distribution.init_mlp_weights(self.mlp)
