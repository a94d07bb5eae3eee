"""Hydra's command-line overrides as typed (``+train.actor.hidden_dims=[128,64]``, ``~seed``)."""

from __future__ import annotations

from collections.abc import Iterable


def override_key(override: str) -> str:
    """The config key an override sets, without Hydra's ``+``, ``++`` or ``~`` prefix:
    ``'++terrain.friction=1.6'`` -> ``'terrain.friction'``."""
    return override.split("=", 1)[0].lstrip("+~")


def override_dict(overrides: Iterable[str]) -> dict[str, str]:
    """key -> value (as typed) of the overrides that set a value; the last one of a key wins."""
    return {override_key(o): o.split("=", 1)[1] for o in overrides if "=" in o}
