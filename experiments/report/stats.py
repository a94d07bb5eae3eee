"""95% intervals over seeds and the verdict an interval gives.

- ``t_interval``: mean ± t_{0.975, n-1} · s/√n over the seed values (Student t); one seed: no interval.
- ``welch_interval``: difference of the means of two independent seed groups, Welch's t
  (unequal variances, Welch-Satterthwaite degrees of freedom).
- ``paired_interval``: mean of per-seed differences (the same policies under two protocols).
- ``interval_verdict``: 'supported' where the interval lies entirely on the paper's side of
  no effect (or of a claim's margin), 'not supported' where it lies entirely on the other side
  of no effect, 'unclear' otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import stats

LEVEL = 0.95


@dataclass(frozen=True)
class Interval:
    n: int            # seeds (Welch: the smaller group)
    mean: float       # the mean, or the difference of the means
    half: float       # half-width of the 95% interval; nan when there is none (one seed)
    df: float = float("nan")

    @property
    def lo(self) -> float:
        return self.mean - self.half

    @property
    def hi(self) -> float:
        return self.mean + self.half

    @property
    def has_interval(self) -> bool:
        return bool(np.isfinite(self.half))


def _finite(values) -> np.ndarray:
    v = np.asarray(list(values), dtype=float)
    return v[np.isfinite(v)]


def t_interval(values) -> Interval:
    """Student-t interval of the mean of the finite values (nan half-width below two)."""
    v = _finite(values)
    n = len(v)
    if n == 0:
        return Interval(0, float("nan"), float("nan"))
    if n == 1:
        return Interval(1, float(v[0]), float("nan"))
    s = float(v.std(ddof=1))
    t = float(stats.t.ppf(0.5 + LEVEL / 2, n - 1))
    return Interval(n, float(v.mean()), t * s / np.sqrt(n), float(n - 1))


def welch_interval(a, b) -> Interval:
    """Interval of mean(a) - mean(b) for two independent groups (Welch); none below two per group."""
    a, b = _finite(a), _finite(b)
    if len(a) == 0 or len(b) == 0:
        return Interval(0, float("nan"), float("nan"))
    diff = float(a.mean() - b.mean())
    n = min(len(a), len(b))
    if n < 2:
        return Interval(n, diff, float("nan"))
    va, vb = a.var(ddof=1) / len(a), b.var(ddof=1) / len(b)
    se2 = va + vb
    if se2 == 0:
        return Interval(n, diff, 0.0, float("inf"))
    df = se2 ** 2 / (va ** 2 / (len(a) - 1) + vb ** 2 / (len(b) - 1))
    return Interval(n, diff, float(stats.t.ppf(0.5 + LEVEL / 2, df) * np.sqrt(se2)), float(df))


def paired_interval(a: dict, b: dict) -> Interval:
    """Interval of the mean of a[s] - b[s] over the seeds s both have."""
    common = sorted(set(a) & set(b))
    return t_interval([a[s] - b[s] for s in common])


def interval_verdict(iv: Interval, null: float = 0.0, direction: int = +1,
                     refute_at: float | None = None) -> str:
    """Where the interval lies relative to `null` (no effect); direction +1: the paper says above.

    refute_at: where a claim with a margin is refuted (default `null`): a ratio claimed to be at
    least 1.05 is supported above 1.05 but refuted only below 1.0, its no effect."""
    refute_at = null if refute_at is None else refute_at
    lo, hi = (iv.lo, iv.hi) if direction > 0 else (-iv.hi, -iv.lo)
    null, refute_at = (null, refute_at) if direction > 0 else (-null, -refute_at)
    if lo > null:
        return "supported"
    if hi < refute_at:
        return "not supported"
    return "unclear"
