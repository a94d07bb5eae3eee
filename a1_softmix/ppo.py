"""rsl-rl's PPO with the two parts of rl_games' a2c_continuous that rsl-rl 5.5.1 lacks:
the bounds loss on the action mean, and value normalisation.

Plugged in by config (conf/train/isaacgymenvs.yaml): ``algorithm.class_name:
"a1_softmix.ppo:BoundedPPO"``; OnPolicyRunner resolves it with rsl-rl's
``resolve_callable`` and calls the inherited ``construct_algorithm``, which passes every
other ``algorithm`` key to ``__init__``.

Bounds loss (rl_games ``A2CAgent.bound_loss``, soft bound 1.1)::

    b_loss = mean over the batch of  sum over action dims of
             relu(mu - 1.1)^2 + relu(-1.1 - mu)^2
    loss  += bounds_loss_coef * b_loss

5.5.1's ``PPO.update`` computes its loss inline and has one hook that adds a term to it:
the symmetry extension's slot (``self.symmetry``). After the actor's forward pass on a
mini-batch it calls ``self.symmetry.compute_loss(actor, batch, n)`` and, when
``use_mirror_loss`` is set, adds ``mirror_loss_coeff`` times the result to the loss, then
averages it over the mini-batches into the returned loss dict. ``_BoundsLossTerm``
fills that slot (its ``augment_batch`` does nothing), so no line of ``update`` is
copied; ``update`` renames the dict's "symmetry" entry to "bounds", which the runner's
logger writes to TensorBoard as ``Loss/bounds`` beside ``Loss/value``, ``Loss/surrogate``
and ``Loss/entropy``. The price: the symmetry extension cannot be used at the same time
(refused in ``__init__``).

Value normalisation (rl_games ``normalize_value``, ``RunningMeanStd``): the critic learns
the return in normalised units. Its output is de-normalised whenever PPO reads a value
for the rollout (``act``, time-out bootstrap, GAE in ``compute_returns``); in ``update``
the running mean/std is updated with the rollout's values and then its returns, and both
are normalised with the statistics after both updates (rl_games normalises the values
between the two, with an unbiased variance: a negligible difference), and the
critic's raw output is used, so the value loss and its clipping (clip_param) work in
normalised units as in rl_games. The statistics live in the critic
(``critic.value_normalizer``): they are saved and loaded with ``critic_state_dict``.
"""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.algorithms import PPO

SOFT_BOUND = 1.1  # rl_games a2c_continuous: soft_bound = 1.1


def bounds_loss(mu: torch.Tensor, bound: float = SOFT_BOUND) -> torch.Tensor:
    """rl_games' bounds loss: squared excess of the action mean beyond +-bound, summed
    over action dims, averaged over the batch."""
    high = torch.clamp_min(mu - bound, 0.0).square()
    low = torch.clamp_max(mu + bound, 0.0).square()
    return (high + low).sum(dim=-1).mean()


class _BoundsLossTerm:
    """Fills PPO.update's symmetry slot: no augmentation, the bounds loss as the extra term."""

    use_mirror_loss = True  # PPO.update adds mirror_loss_coeff * compute_loss(...) to its loss

    def __init__(self, coef: float):
        self.mirror_loss_coeff = coef

    def augment_batch(self, batch, original_batch_size: int) -> None:
        pass

    def compute_loss(self, actor, batch, original_batch_size: int) -> torch.Tensor:
        # The actor has just run on this mini-batch (stochastic_output=True): its
        # distribution holds the mean of every sample.
        return bounds_loss(actor.output_mean[:original_batch_size])


class ValueNormalizer(nn.Module):
    """rl_games' RunningMeanStd for the value (epsilon 1e-5 inside the sqrt, clamp +-5)."""

    def __init__(self, epsilon: float = 1e-5, clip: float = 5.0):
        super().__init__()
        self.epsilon, self.clip = epsilon, clip
        self.register_buffer("running_mean", torch.zeros(1, dtype=torch.float64))
        self.register_buffer("running_var", torch.ones(1, dtype=torch.float64))
        self.register_buffer("count", torch.ones((), dtype=torch.float64))  # rl_games starts at 1

    @torch.no_grad()
    def update(self, x: torch.Tensor) -> None:
        x = x.reshape(-1).double()
        mean, var, n = x.mean(), x.var(unbiased=False), x.numel()
        delta, total = mean - self.running_mean, self.count + n
        m2 = self.running_var * self.count + var * n + delta.square() * self.count * n / total
        self.running_mean.copy_(self.running_mean + delta * n / total)
        self.running_var.copy_(m2 / total)
        self.count.copy_(total)

    def _std(self) -> torch.Tensor:
        return torch.sqrt(self.running_var.float() + self.epsilon)

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return ((x - self.running_mean.float()) / self._std()).clamp(-self.clip, self.clip)

    def denormalize(self, y: torch.Tensor) -> torch.Tensor:
        return y.clamp(-self.clip, self.clip) * self._std() + self.running_mean.float()


class BoundedPPO(PPO):
    """rsl-rl PPO plus rl_games' bounds loss (``bounds_loss_coef``) and optional value
    normalisation (``normalize_value``). With both off it is plain PPO.

    ``update_threads``: torch threads for ``update`` (None: leave them); afterwards the
    thread count goes back to what it was, so the rollout's tiny MLP keeps its one thread
    and no idle OpenMP thread spins on a core the physics workers need (runner.Runner).
    """

    update_threads: int | None = None

    def __init__(self, actor, critic, storage, bounds_loss_coef: float = 0.0, normalize_value: bool = False,
                 **kwargs) -> None:
        if bounds_loss_coef and kwargs.get("symmetry_cfg"):
            raise ValueError("BoundedPPO: bounds_loss_coef uses PPO's symmetry slot; give no symmetry_cfg")
        super().__init__(actor, critic, storage, **kwargs)
        self.bounds_loss_coef = float(bounds_loss_coef)
        if self.bounds_loss_coef:
            self.symmetry = _BoundsLossTerm(self.bounds_loss_coef)
        self.value_normalizer: ValueNormalizer | None = None
        self._normalized_values = False  # True inside update: the critic's raw (normalised) output
        if normalize_value:
            self._raw_critic.add_module("value_normalizer", ValueNormalizer().to(self.device))
            self.value_normalizer = self._raw_critic.value_normalizer
            self._raw_critic.register_forward_hook(self._denormalize_value)

    def _denormalize_value(self, module, args, output):
        return output if self._normalized_values else self.value_normalizer.denormalize(output)

    def update(self) -> dict[str, float]:
        before = torch.get_num_threads()
        if self.update_threads:
            torch.set_num_threads(self.update_threads)
        try:
            return self._update()
        finally:
            torch.set_num_threads(before)

    def _update(self) -> dict[str, float]:
        if self.value_normalizer is not None:
            st, vn = self.storage, self.value_normalizer
            with torch.no_grad():
                vn.update(st.values)  # values, then returns, as rl_games' prepare_dataset
                vn.update(st.returns)
                st.values.copy_(vn.normalize(st.values))
                st.returns.copy_(vn.normalize(st.returns))
            self._normalized_values = True
        try:
            loss_dict = super().update()
        finally:
            self._normalized_values = False
        if isinstance(self.symmetry, _BoundsLossTerm):
            loss_dict["bounds"] = loss_dict.pop("symmetry")
        return loss_dict
